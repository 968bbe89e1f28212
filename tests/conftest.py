"""Fixtures: the packed FMUs in dist/ (built by `cargo xtask fmus`, which `cargo xtask test`
runs first), their model descriptions, and extracted copies for FMU2Slave."""

from pathlib import Path

import pytest
from fmpy import extract, read_model_description

ROOT = Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"


def _fmu(name: str) -> Path:
    path = DIST / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo xtask fmus` (or `cargo xtask test`) first")
    return path


@pytest.fixture(scope="session")
def plant_fmu() -> Path:
    return _fmu("CE150Plant")


@pytest.fixture(scope="session")
def controller_fmu() -> Path:
    return _fmu("DOBController")


@pytest.fixture(scope="session")
def plant_md(plant_fmu):
    return read_model_description(str(plant_fmu))


@pytest.fixture(scope="session")
def controller_md(controller_fmu):
    return read_model_description(str(controller_fmu))


@pytest.fixture(scope="session")
def plant_dir(plant_fmu, tmp_path_factory) -> Path:
    return Path(extract(str(plant_fmu), str(tmp_path_factory.mktemp("plant"))))


@pytest.fixture(scope="session")
def controller_dir(controller_fmu, tmp_path_factory) -> Path:
    return Path(extract(str(controller_fmu), str(tmp_path_factory.mktemp("controller"))))
