/* The variadic fmi2CallbackLogger: formats the FMU's printf-style message and hands the result
 * to the sink function that the importer stores at the start of the component environment.
 * Stable Rust cannot define C-variadic functions, hence this small C file. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*fmi_import_sink)(void *env, const char *instance, int status,
                                const char *category, const char *message);

/* Layout shared with `LogEnv` in logger.rs (#[repr(C)], sink first). */
typedef struct {
  fmi_import_sink sink;
} fmi_import_env;

void fmi_import_logger(void *env, const char *instance, int status,
                       const char *category, const char *message, ...) {
  if (env == NULL) {
    /* An FMU that loses the environment pointer: still show errors somewhere. */
    if (message != NULL && status >= 1)
      fprintf(stderr, "[%s] [%s] %s\n", instance ? instance : "?",
              category ? category : "?", message);
    return;
  }
  fmi_import_sink sink = ((fmi_import_env *)env)->sink;
  if (message == NULL) {
    sink(env, instance, status, category, NULL);
    return;
  }
  char small[512];
  va_list args;
  va_start(args, message);
  int n = vsnprintf(small, sizeof small, message, args);
  va_end(args);
  if (n < 0) {
    sink(env, instance, status, category, message); /* unformattable: show it raw */
    return;
  }
  if ((size_t)n < sizeof small) {
    sink(env, instance, status, category, small);
    return;
  }
  char *big = malloc((size_t)n + 1);
  if (big == NULL) {
    sink(env, instance, status, category, small); /* truncated rather than lost */
    return;
  }
  va_start(args, message);
  vsnprintf(big, (size_t)n + 1, message, args);
  va_end(args);
  sink(env, instance, status, category, big);
  free(big);
}
