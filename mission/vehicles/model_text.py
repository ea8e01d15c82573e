"""A model file's XML as the parsers get it (mission.vehicles.models.add_model_file): its file
references made file:// URLs against its folder, its <collision> or <visual> elements left out on
request, the lines of what remains where they were (so that Drake's messages name the file's own
line numbers), and a file of bytes that are not UTF-8 said to be so.
"""

from __future__ import annotations

import re
from pathlib import Path

DRAKE_NAMESPACE = "http://drake.mit.edu"  # the models' xmlns:drake


def _undeclared_non_utf8(path) -> bool:
    """A model file whose bytes are not UTF-8, with no byte-order mark or XML declaration naming
    its encoding (an XML parser reads such a file as UTF-8 and stops at a "bad token")."""
    data = Path(path).read_bytes()
    if data.startswith((b"\xef\xbb\xbf", b"\xff\xfe", b"\xfe\xff")):
        return False
    if re.match(rb"\s*<\?xml[^>]*encoding=", data):
        return False
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return True
    return False


def model_text(path: Path, *, collision: bool, visual: bool = True) -> str:
    """The XML of the model file at `path` with its relative file references made file:// URLs,
    and without <collision> elements unless `collision` (<visual> unless `visual`). Raises
    RuntimeError for text that is not XML (as Drake would)."""
    import xml.etree.ElementTree as ElementTree

    ElementTree.register_namespace("drake", DRAKE_NAMESPACE)  # keep Drake's prefix on write
    # Comments kept: their lines keep Drake's line numbers the file's, as the removed
    # elements' line breaks do (`_remove_keeping_lines`). (Not exactly: a start tag written over
    # several lines is written back on one, and the lines after it shift up.)
    parser = ElementTree.XMLParser(target=ElementTree.TreeBuilder(insert_comments=True))
    try:
        tree = ElementTree.parse(path, parser)
    except (ElementTree.ParseError, UnicodeDecodeError) as error:
        if _undeclared_non_utf8(path):  # said as for a scenario file that is not UTF-8
            raise RuntimeError(
                f"{path}: not UTF-8 (nor declared another encoding); save it as UTF-8"
            ) from None
        raise RuntimeError(f"{path}: not valid XML ({error})") from None
    _merge_value_comments(tree.getroot(), ElementTree)
    left_out = [tag for tag, kept in (("collision", collision), ("visual", visual)) if not kept]
    for link in tree.getroot().iter("link"):
        for tag in left_out:
            for element in link.findall(tag):
                _remove_keeping_lines(link, element, ElementTree)
    folder = path.parent
    for element in tree.getroot().iter():
        if element.tag == "uri" and element.text:
            element.text = _absolute(element.text.strip(), folder)
        if "filename" in element.attrib:
            element.set("filename", _absolute(element.get("filename"), folder))
    # ElementTree drops what precedes the root element (the XML declaration, comments): as many
    # line breaks in their place keep Drake's line numbers those of the file
    head = re.search(r"<\s*(robot|sdf)\b", path.read_text(errors="replace"))
    lines = "\n" * (head.string.count("\n", 0, head.start()) if head else 0)
    return lines + ElementTree.tostring(tree.getroot(), encoding="unicode")


def _merge_value_comments(root, ElementTree) -> None:
    """Drops the comments inside value elements (`<uri>t.obj<!-- hull --></uri>`, `<pose>1 0 0
    <!-- roll --> 0 0 0</pose>`), their text joined as the file means it: a kept comment would
    split the value, and Drake would read only its first part."""
    values = [
        element
        for element in root.iter()
        if len(element) and all(child.tag is ElementTree.Comment for child in element)
    ]
    for element in values:
        text = (element.text or "") + "".join(child.tail or "" for child in element)
        for child in list(element):
            element.remove(child)
        element.text = text


def _remove_keeping_lines(parent, element, ElementTree) -> None:
    """Removes `element` from `parent`, its line breaks left in its place (in the text before
    it), so that Drake's messages about what follows name the file's own line numbers."""
    tail, element.tail = element.tail, None
    kept = "\n" * ElementTree.tostring(element, encoding="unicode").count("\n") + (tail or "")
    children = list(parent)
    index = children.index(element)
    if index:
        before = children[index - 1]
        before.tail = (before.tail or "") + kept
    else:
        parent.text = (parent.text or "") + kept
    parent.remove(element)


def _absolute(reference: str, folder: Path) -> str:
    """A file reference inside a model as a file:// URL against the model's folder (Drake takes
    no plain path in a model parsed from a string), unless it is a URL already (package://,
    file://, model://)."""
    if "://" in reference:
        return reference
    return (folder / reference).resolve().as_uri()
