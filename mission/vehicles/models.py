"""Loading the SDF models of `sdf_models/` through `package://spacecraft_missions/...` URIs."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pydrake is not needed to find the files (scenario validation uses this module)
    from pydrake.multibody.parsing import Parser

PACKAGE_NAME = "spacecraft_missions"
MODELS_DIR = Path(__file__).resolve().parents[2] / "sdf_models"
DRAKE_NAMESPACE = "http://drake.mit.edu"  # the models' xmlns:drake


def model_url(file_name: str) -> str:
    """The package:// URL of an SDF file in sdf_models/ (e.g. "spatial_spacecraft.sdf")."""
    return f"package://{PACKAGE_NAME}/{file_name}"


def models_dir() -> Path:
    """The folder holding `package.xml` and the SDF files (source tree or installed copy)."""
    if (MODELS_DIR / "package.xml").exists():
        return MODELS_DIR
    for installed in (
        Path(__file__).resolve().parent / "sdf_models",
        Path(sys.prefix) / "share" / "spacecraft-missions" / "sdf_models",  # wheel data files
    ):
        if (installed / "package.xml").exists():
            return installed
    raise FileNotFoundError(f"sdf_models/package.xml not found next to {Path(__file__).parent}")


def add_sdf_model(parser: Parser, url: str, *, collision: bool = True):
    """Adds the SDF model at the package `url`; returns its model instances.

    With collision=False its <collision> elements are left out (parsed from a string, so the
    file must not refer to meshes or includes by relative path: this project's models are made
    of primitives only). The mission's simulation plant
    models no contact (free space; the grasp IK keeps the arm clear of the base with its own
    plant), and a continuous plant with collision geometry evaluates SceneGraph's geometry query
    at every derivative, which pulls every geometry source's poses (the debris' included).
    """
    parser = configure_parser(parser)
    if collision:
        return parser.AddModels(url=url)
    import xml.etree.ElementTree as ElementTree

    path = parser.package_map().ResolveUrl(url)
    ElementTree.register_namespace("drake", DRAKE_NAMESPACE)  # keep Drake's prefix on write
    tree = ElementTree.parse(path)
    for link in tree.getroot().iter("link"):
        for element in link.findall("collision"):
            link.remove(element)
    return parser.AddModelsFromString(
        ElementTree.tostring(tree.getroot(), encoding="unicode"), "sdf"
    )


def configure_parser(parser: Parser) -> Parser:
    """Registers this project's package so `package://spacecraft_missions/...` URIs resolve."""
    package_map = parser.package_map()
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(models_dir() / "package.xml"))
    return parser
