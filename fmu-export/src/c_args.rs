//! The importer's C arguments, checked the same way for every FMI version: arrays that may be
//! NULL only when empty, output pointers, C strings, and a caught panic's text. A bad argument
//! is a [`BadArgument`], which each version's `Failure` takes as an `Error`.

use std::ffi::{CStr, c_char};

/// An argument the importer got wrong, said in words.
#[derive(Debug)]
pub struct BadArgument(pub String);

/// The text of a caught panic's payload.
pub fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".into())
}

/// Why `n` elements at `p` cannot be taken, if they cannot.
#[inline]
fn refused<T>(p: *const T, n: usize, what: &str) -> Option<BadArgument> {
    if p.is_null() {
        return Some(BadArgument(format!("{what} is NULL but its length is {n}")));
    }
    if n > isize::MAX as usize / size_of::<T>().max(1) {
        return Some(BadArgument(format!("{what} length {n} is implausible")));
    }
    None
}

/// A slice from an importer's array: length 0 may come with NULL, NULL with a length is an error.
///
/// # Safety
/// If non-NULL, `p` must point to `n` valid `T`.
#[inline]
pub unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], BadArgument> {
    if n == 0 {
        return Ok(&[]);
    }
    if let Some(e) = refused(p, n, what) {
        return Err(e);
    }
    // SAFETY: non-NULL, and the importer promises `n` elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// If non-NULL, `p` must point to `n` writable `T` not aliased by other arguments.
#[inline]
pub unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], BadArgument> {
    if n == 0 {
        return Ok(&mut []);
    }
    if let Some(e) = refused(p.cast_const(), n, what) {
        return Err(e);
    }
    // SAFETY: non-NULL, and the importer promises `n` writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Checks an output pointer for a single value.
///
/// # Safety
/// `p` must be NULL or point to a writable `T` that outlives `'a`.
pub unsafe fn out<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, BadArgument> {
    // SAFETY: per the contract, a non-NULL `p` points to a writable `T`.
    unsafe { p.as_mut() }.ok_or_else(|| BadArgument(format!("{what} is NULL")))
}

/// A C string as text (lossy), `None` for NULL.
///
/// # Safety
/// `s` must be NULL or a NUL-terminated string.
pub unsafe fn text(s: *const c_char) -> Option<String> {
    // SAFETY: non-NULL strings from the importer are NUL-terminated.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_may_be_null_only_when_empty() {
        // SAFETY: NULL with length 0 is never read; the local array holds 2 elements.
        unsafe {
            assert!(slice::<f64>(std::ptr::null(), 0, "x").unwrap().is_empty());
            let e = slice::<f64>(std::ptr::null(), 3, "x").unwrap_err();
            assert_eq!(e.0, "x is NULL but its length is 3");
            let a = [1.0, 2.0];
            assert_eq!(slice(a.as_ptr(), 2, "a").unwrap(), &[1.0, 2.0]);
            let e = slice_mut::<u64>(std::ptr::dangling_mut(), usize::MAX, "v").unwrap_err();
            assert_eq!(e.0, format!("v length {} is implausible", usize::MAX));
            assert_eq!(
                out::<i32>(std::ptr::null_mut(), "size").unwrap_err().0,
                "size is NULL"
            );
            assert_eq!(text(std::ptr::null()), None);
            assert_eq!(text(c"ab".as_ptr()).as_deref(), Some("ab"));
        }
    }
}
