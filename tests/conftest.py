"""Fixtures: the packed FMUs in dist/ (FMI 2.0) and dist/fmi3/ (FMI 3.0), built by `cargo xtask
fmus`, which `cargo xtask test` runs first; their model descriptions, and extracted copies for
FMU2Slave and FMU3Slave."""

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


@pytest.fixture(scope="session")
def plant3_fmu() -> Path:
    return _fmu("fmi3/CE150Plant")


@pytest.fixture(scope="session")
def controller3_fmu() -> Path:
    return _fmu("fmi3/DOBController")


@pytest.fixture(scope="session")
def plant3_md(plant3_fmu):
    return read_model_description(str(plant3_fmu))


@pytest.fixture(scope="session")
def controller3_md(controller3_fmu):
    return read_model_description(str(controller3_fmu))


@pytest.fixture(scope="session")
def plant3_dir(plant3_fmu, tmp_path_factory) -> Path:
    return Path(extract(str(plant3_fmu), str(tmp_path_factory.mktemp("plant3"))))


@pytest.fixture(scope="session")
def controller3_dir(controller3_fmu, tmp_path_factory) -> Path:
    return Path(extract(str(controller3_fmu), str(tmp_path_factory.mktemp("controller3"))))


@pytest.fixture(scope="session")
def controller_se_fmu() -> Path:
    return _fmu("fmi3/DOBControllerSE")
