"""Finding and parsing spacecraft model files: SDF or URDF, by path or by `package://` URL.

This project's own models live in `sdf_models/`, the package `spacecraft_missions`, which every
parser here knows (`package://spacecraft_missions/spatial_spacecraft.sdf`). A scenario names its
own model with `spacecraft.model`: a file path, which the loader makes absolute against the
scenario file's folder (`resolve_reference`), or a `package://<name>/<path>` URL whose package
folder `spacecraft.packages` gives (`{name: folder}`, also relative to the scenario file). A
scenario therefore keeps its model in one canonical form, an absolute path or a package URL, and a
report's scenario block names the very file its legs were solved with.

Finding a file needs no pydrake (scenario validation uses this module); parsing does.
"""

from __future__ import annotations

import hashlib
import sys
import urllib.parse
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from mission.errors import ScenarioError
from mission.vehicles.model_text import model_text

if TYPE_CHECKING:  # pydrake is not needed to find the files
    from pydrake.multibody.parsing import Parser

PACKAGE_NAME = "spacecraft_missions"
MODELS_DIR = Path(__file__).resolve().parents[2] / "sdf_models"
PACKAGE_SCHEME = "package://"
MODEL_FORMATS = {".sdf": "sdf", ".urdf": "urdf"}  # file suffix -> Drake's parser format
HULL_MESH_FORMATS = (".obj", ".vtk", ".gltf")  # collision meshes Drake takes a convex hull of


def model_url(file_name: str) -> str:
    """The package:// URL of a file in sdf_models/ (e.g. "spatial_spacecraft.sdf")."""
    return f"{PACKAGE_SCHEME}{PACKAGE_NAME}/{file_name}"


def models_dir() -> Path:
    """The folder holding `package.xml` and the models (source tree or installed copy)."""
    if (MODELS_DIR / "package.xml").exists():
        return MODELS_DIR
    for installed in (
        Path(__file__).resolve().parent / "sdf_models",
        Path(sys.prefix) / "share" / "spacecraft-missions" / "sdf_models",  # wheel data files
    ):
        if (installed / "package.xml").exists():
            return installed
    raise FileNotFoundError(f"sdf_models/package.xml not found next to {Path(__file__).parent}")


# --- references: what a scenario's spacecraft.model and spacecraft.packages hold --------------
def resolve_reference(reference: str, folder: Path | None) -> str:
    """The canonical form of a `spacecraft.model` value: a package URL as given; a path (or a
    file:// URL) made absolute against `folder` (the scenario file's; the current directory when
    None). A bare file
    name that is not there but is one of this project's models (e.g. "spatial_spacecraft.sdf", as
    scenarios and reports named them before) becomes that model's package URL."""
    if reference.startswith(PACKAGE_SCHEME):
        return reference
    if reference.startswith("file://"):  # a file URL names a path
        reference = urllib.parse.unquote(urllib.parse.urlparse(reference).path)
    path = Path(reference).expanduser()
    absolute = path if path.is_absolute() else Path(folder or Path.cwd()) / path
    if not absolute.exists() and path.name == reference and (models_dir() / reference).is_file():
        return model_url(reference)
    return str(absolute.resolve())


def resolve_packages(packages: Mapping[str, str], folder: Path | None) -> dict[str, str]:
    """`spacecraft.packages` with each folder made absolute against `folder`."""
    base = Path(folder or Path.cwd())
    return {
        name: str((base / Path(path).expanduser()).resolve()) for name, path in packages.items()
    }


def model_digest(reference: str, packages: Mapping[str, str]) -> str:
    """SHA-256 (hex) of the model a resolved `spacecraft.model` names: its file's bytes, then
    those of each model file it includes (`included_models`; none: the file's own SHA-256). What
    the legs of a model depend on beyond its name: the leg store keys by it, so an edited file,
    or an edited part it includes, is not read as the old one. Meshes are left out: they carry
    no mass or inertia."""
    digest = hashlib.sha256(model_file(reference, packages).read_bytes())
    for included in included_models(reference, packages):
        digest.update(hashlib.sha256(included.read_bytes()).digest())
    return digest.hexdigest()


def spacecraft_digest(spacecraft) -> str:
    """`model_digest` of a scenario's `spacecraft` block (its model and packages): what reports,
    leg JSONs and the leg store hold of the model's content."""
    return model_digest(spacecraft.model, dict(spacecraft.packages))


def portable_spacecraft(craft: dict) -> dict:
    """A `spacecraft` block (plain data) by what its model is, not where it lies: a model path
    by its file name, the package folders by their names (this project's package URLs as they
    are). With `spacecraft_digest` beside it, it names a model wherever the user keeps it (the
    leg store's keys, a campaign's `--base`)."""
    craft = dict(craft)
    if "model" in craft and not str(craft["model"]).startswith(PACKAGE_SCHEME):
        craft["model"] = Path(craft["model"]).name
    if craft.get("packages"):
        craft["packages"] = {name: "" for name in sorted(craft["packages"])}
    return craft


def model_file(reference: str, packages: Mapping[str, str]) -> Path:
    """The file a resolved `spacecraft.model` names (a package URL through `packages` or this
    project's package).

    Raises:
        ScenarioError: naming `spacecraft.model`: an unknown package, a missing file, or a file
            that is neither SDF nor URDF; naming `spacecraft.packages.NAME`: the folder of the
            package it names is missing or a file.
    """
    if reference.startswith(PACKAGE_SCHEME):
        name, _, inner = reference[len(PACKAGE_SCHEME) :].partition("/")
        folders = {PACKAGE_NAME: str(models_dir()), **packages}
        if name not in folders:
            known = ", ".join(sorted(folders))
            raise ScenarioError(
                f"spacecraft.model: {reference} names the package {name!r}, which "
                f"spacecraft.packages does not give (known packages: {known})"
            )
        if name != PACKAGE_NAME:  # a missing package folder is the package's fault, not the file's
            check_packages({name: folders[name]})
        path = Path(folders[name]) / inner
    else:
        path = Path(reference)
    if path.suffix.lower() not in MODEL_FORMATS:
        raise ScenarioError(
            f"spacecraft.model: {reference} is neither an SDF (.sdf) nor a URDF (.urdf) file"
        )
    if path.is_dir():
        raise ScenarioError(f"spacecraft.model: {path} is a folder, not an SDF or URDF file")
    if not path.is_file():
        raise ScenarioError(f"spacecraft.model: no such file {path}")
    return path


def check_file_references(reference: str, packages: Mapping[str, str]) -> None:
    """Every mesh file the model and the models it includes name (URDF <mesh filename=...>, SDF
    <mesh><uri>) exists, and a collision mesh is of a kind Drake can take its convex hull of.
    Drake reads meshes only when it builds a scene (the simulation's, the grasp's), so a missing
    mesh would otherwise pass the load and the planning and stop `mission simulate` at its start.
    Other references (a plugin's library, a material script) and packages that Drake's own
    package map resolves (drake, drake_models) are left to Drake.

    Raises:
        ScenarioError: naming `spacecraft.model`, the reference and what is missing.
    """
    tree = _model_tree(reference, packages)
    top = tree[0][0]
    for model, references in tree:
        for kind, name, target in references:
            if kind == "include" and model != top and "://" not in name:
                # the model file's own relative includes are read against its folder (it is
                # parsed from its text); Drake reads those of an included file against the
                # working directory, which would be another file than the one checked here
                raise ScenarioError(
                    f"spacecraft.model: {model.name}, which {top.name} includes, includes {name} "
                    "by a relative path, which Drake would look for in the working directory; "
                    "name it by a package:// URL (spacecraft.packages) or an absolute path"
                )
            if kind == "include" or target is None:
                continue
            if not target.exists():
                raise ScenarioError(
                    f"spacecraft.model: {model.name} refers to {name}, and there is no {target}"
                )
            if kind == "collision mesh" and target.suffix.lower() not in HULL_MESH_FORMATS:
                raise ScenarioError(
                    f"spacecraft.model: {model.name}: the collision mesh {name} is not one of "
                    f"{', '.join(HULL_MESH_FORMATS)} (Drake takes the convex hull of those only; "
                    "convert it, or give the link a primitive collision shape)"
                )


def included_models(reference: str, packages: Mapping[str, str]) -> list[Path]:
    """The model files the model includes (SDF <include><uri> naming a file), and the ones they
    include, each once, in document order."""
    return [model for model, _ in _model_tree(reference, packages)[1:]]


def model_files(reference: str, packages: Mapping[str, str]) -> list[Path]:
    """Every file the model reads: its file, the model files it includes and their meshes (what
    no output of a command may overwrite)."""
    tree = _model_tree(reference, packages)
    meshes = [
        target
        for _, references in tree
        for kind, _, target in references
        if kind != "include" and target is not None and target.is_file()
    ]
    return list(dict.fromkeys([model for model, _ in tree] + meshes))


def _model_tree(reference: str, packages: Mapping[str, str]):
    """[(model file, its file references (`_references`))] of the model file and of every model
    file it includes, followed to any depth, each once, in document order: what the digest, the
    reference checks and the inputs of a command read, each file parsed once."""
    folders = _folders(packages)
    top = model_file(reference, packages)
    tree, seen, pending = [], {top}, [top]
    while pending:
        model = pending.pop(0)
        references = list(_references(model, folders))
        tree.append((model, references))
        for kind, _, target in references:
            if kind == "include" and target is not None and target.is_file():
                if target not in seen:
                    seen.add(target)
                    pending.append(target)
    return tree


def _folders(packages: Mapping[str, str]) -> dict[str, str]:
    return {PACKAGE_NAME: str(models_dir()), **packages}


def _references(model: Path, folders: Mapping[str, str]):
    """(kind, name, target) of each file reference in the model file: kind "include" (an SDF
    <include><uri>), "collision mesh" or "mesh" (URDF filename=, SDF <mesh><uri>); target the
    file it names, None for a URL Drake resolves itself. Nothing for a file that is not XML (the
    model's inspection says so, as Drake's parser reports it)."""
    import xml.etree.ElementTree as ElementTree

    try:
        root = ElementTree.parse(model).getroot()
    except (ElementTree.ParseError, UnicodeDecodeError, OSError):
        return
    for include in root.iter("include"):
        for name in _texts(include.findall("uri")):
            yield "include", name, _referenced_path(name, model, folders)
    collision = {id(mesh) for element in root.iter("collision") for mesh in element.iter("mesh")}
    for mesh in root.iter("mesh"):
        kind = "collision mesh" if id(mesh) in collision else "mesh"
        for name in _texts([mesh.get("filename")] + [uri.text for uri in mesh.findall("uri")]):
            yield kind, name, _referenced_path(name, model, folders)


def _texts(items) -> list[str]:
    """The non-empty strings among `items` (attribute values or element texts), stripped."""
    texts = [item.text if hasattr(item, "text") else item for item in items]
    return [text.strip() for text in texts if text and text.strip()]


def _drake_knows(package: str) -> bool:
    from pydrake.multibody.parsing import PackageMap  # local: finding files needs no pydrake

    return PackageMap().Contains(package)


def _referenced_path(name: str, model: Path, folders: Mapping[str, str]) -> Path | None:
    """The file a reference inside a model names; None for a scheme Drake resolves itself."""
    if name.startswith(PACKAGE_SCHEME):
        package, _, inner = name[len(PACKAGE_SCHEME) :].partition("/")
        if package not in folders and _drake_knows(package):
            return None
        if package not in folders:
            raise ScenarioError(
                f"spacecraft.model: {model.name} refers to {name}, a package that "
                f"spacecraft.packages does not give (known: {', '.join(sorted(folders))})"
            )
        return Path(folders[package]) / inner
    if name.startswith("file://"):
        return Path(urllib.parse.unquote(urllib.parse.urlparse(name).path))
    if "://" in name:
        return None  # model:// and the like
    return model.parent / name


def check_packages(packages: Mapping[str, str]) -> None:
    """Each `spacecraft.packages` entry names a folder that exists, under a name of its own."""
    for name, folder in packages.items():
        if name == PACKAGE_NAME:
            raise ScenarioError(
                f"spacecraft.packages.{name}: this project's own package; choose another name"
            )
        if not name or "/" in name:
            raise ScenarioError(f"spacecraft.packages: {name!r} is not a package name")
        if Path(folder).is_file():
            raise ScenarioError(f"spacecraft.packages.{name}: {folder} is a file, not a folder")
        if not Path(folder).is_dir():
            raise ScenarioError(f"spacecraft.packages.{name}: no such folder {folder}")


# --- parsing ---------------------------------------------------------------------------------
def configure_parser(parser: Parser, packages: Iterable[tuple[str, str]] = ()) -> Parser:
    """Registers this project's package and `packages` ((name, folder) pairs) on `parser`, so
    their `package://` URLs resolve."""
    package_map = parser.package_map()
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(models_dir() / "package.xml"))
    for name, folder in packages:
        if not package_map.Contains(name):
            package_map.Add(name, folder)
    return parser


def add_model_file(
    parser: Parser, reference: str, packages: Mapping[str, str], *, collision=True, visual=True
):
    """Adds the models of the SDF or URDF file `reference` names; returns their instances.

    The file is read as XML, its file references (SDF <uri>, URDF filename=) made file:// URLs
    against its folder, and parsed from the string: Drake resolves a relative <include> against
    the working directory, not the including file, as SDFormat means it. With collision=False
    the links' <collision> elements are left out too: the mission's simulation plant models no
    contact (free space; the grasp IK keeps the arm clear of the base with its own plant), and a
    continuous plant with collision geometry evaluates SceneGraph's geometry query at every
    derivative. With visual=False the <visual> elements are left out (a check of the collision
    geometry alone, which must not fetch a visual mesh: `mission.vehicles.geometry_extent`).

    Raises:
        RuntimeError: Drake's parser's, for a file it cannot parse.
    """
    path = model_file(reference, packages)
    text = model_text(path, collision=collision, visual=visual)
    return parser.AddModelsFromString(text, MODEL_FORMATS[path.suffix.lower()])
