"""Safe YAML loading that keeps line/column marks (docs/design.md section 6, Tavern style).

``load_yaml_file(path, display)`` composes the node graph with a ``yaml.SafeLoader`` and builds
plain Python values from it, except that mappings become ``MarkedDict`` and sequences
``MarkedList``: ordinary ``dict`` / ``list`` subclasses that also record the ``Location`` of the
container, of every key and of every value (1-based line and column). Scalars are constructed
by PyYAML's safe constructor (so ``1`` is an int, ``0.5`` a float, ``null`` None) and their
source text is kept too (``raw``), so a title like ``No`` can be read back as the text it is.

Duplicate keys are an error (PyYAML silently keeps the last one). A YAML syntax error becomes a
``SpecError`` whose location is the mark PyYAML reports and whose message is its problem text.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

from vdspec.errors import Location, Problem, SpecError


class MarkedDict(dict):
    """A dict that knows where it, each key and each value came from."""

    loc: Location
    key_locs: dict[str, Location]
    value_locs: dict[str, Location]
    raw: dict[str, str | None]  # source text of scalar values (None for containers)

    def __init__(self, *args, loc: Location | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.loc = loc or Location("")
        self.key_locs = {}
        self.value_locs = {}
        self.raw = {}

    def key_loc(self, key: str) -> Location:
        return self.key_locs.get(key, self.loc)

    def value_loc(self, key: str) -> Location:
        return self.value_locs.get(key, self.key_loc(key))


class MarkedList(list):
    """A list that knows where it and each item came from."""

    loc: Location
    item_locs: list[Location]
    raw: list[str | None]

    def __init__(self, *args, loc: Location | None = None):
        super().__init__(*args)
        self.loc = loc or Location("")
        self.item_locs = []
        self.raw = []

    def item_loc(self, index: int) -> Location:
        if 0 <= index < len(self.item_locs):
            return self.item_locs[index]
        return self.loc


def _loc(file: str, mark) -> Location:
    if mark is None:
        return Location(file)
    return Location(file, mark.line + 1, mark.column + 1)


_SYNTAX_HINTS = (
    ("found character '\\t'", "YAML indents with spaces, never tabs"),
    ("mapping values are not allowed", "a value containing ': ' must be quoted, e.g. title: \"A: B\""),
    ("found undefined alias", "define the anchor (&name) before using the alias (*name)"),
    ("expected <block end>", "check the indentation of this line against the lines above"),
    ("could not find expected ':'", "a key needs ': ' after it; check the line above for a missing ':' or quote"),
    ("found unexpected end of stream", "a quote or bracket is not closed"),
    ("expected a single document", "keep one YAML document per file (remove the '---' separator)"),
)


_ITEM_PREFIX = re.compile(r"^(\s*(?:-\s+)*)")


def _over_indented(lines: list[str], index: int) -> str | None:
    """The indentation hint when line ``index`` starts further right than the text of the line
    above, which holds a value: YAML then reads the line as the continuation of that value and
    stumbles on its ': ' ("mapping values are not allowed here"). None otherwise."""
    if not 0 <= index < len(lines):
        return None
    line = lines[index]
    indent = len(line) - len(line.lstrip(" "))
    for j in range(index - 1, -1, -1):
        above = lines[j].rstrip()
        stripped = above.strip()
        if not stripped or stripped.startswith("#"):
            continue
        match = _ITEM_PREFIX.match(above)
        assert match is not None  # the pattern's groups are all optional: it matches every line
        content = len(match.group(1))
        body = above[content:]
        if not body or body.endswith(":") or re.match(r"^[^#]*:\s+#", body):
            return None  # a key that opens a nested block: deeper indentation is right
        if indent <= content:
            return None
        key = re.match(r"^([^:#]+?):\s", body)
        what = f"the key '{key.group(1).strip()}'" if key else "the text"
        return (f"check the indentation: line {index + 1} starts further right (column {indent + 1}) "
                f"than {what} on line {j + 1} (column {content + 1}), so YAML reads it as the "
                "continuation of that value; keys of one mapping start in the same column")
    return None


def _syntax_error(exc: yaml.YAMLError, display: str, text: str) -> SpecError:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    message = f"invalid YAML: {problem}"
    if context:
        message += f" ({context}"
        cmark = getattr(exc, "context_mark", None)
        if cmark is not None and mark is not None and cmark.line != mark.line:
            message += f" at line {cmark.line + 1}"
        message += ")"
    hint = None
    for needle, advice in _SYNTAX_HINTS:
        if needle in str(exc):
            hint = advice
            break
    if mark is not None and "mapping values are not allowed" in str(exc):
        over = _over_indented(text.splitlines(), mark.line)
        if over is not None:
            hint = over + "; or, if a value contains ': ', quote it, e.g. title: \"A: B\""
    if mark is not None:
        lines = text.splitlines()
        if 0 <= mark.line < len(lines):
            quoted = f"line {mark.line + 1}: {lines[mark.line].rstrip()}"
            hint = f"{hint}; {quoted}" if hint else quoted
    return SpecError([Problem(_loc(display, mark), message, hint)])


class MarkedLoader(yaml.SafeLoader):
    """SafeLoader that builds MarkedDict / MarkedList from the composed node graph."""

    def __init__(self, stream, display: str):
        super().__init__(stream)
        self.display = display
        self.problems: list[Problem] = []

    # --- building values from nodes --------------------------------------------------------

    def build(self, node, depth: int = 0) -> Any:
        if depth > 200:
            self.problems.append(
                Problem(_loc(self.display, node.start_mark), "YAML nesting is too deep (recursive alias?)")
            )
            return None
        if isinstance(node, MappingNode):
            return self._build_mapping(node, depth)
        if isinstance(node, SequenceNode):
            out = MarkedList(loc=_loc(self.display, node.start_mark))
            for item in node.value:
                out.append(self.build(item, depth + 1))
                out.item_locs.append(_loc(self.display, item.start_mark))
                out.raw.append(item.value if isinstance(item, ScalarNode) else None)
            return out
        return self.construct_object(node, deep=True)

    def _build_mapping(self, node: MappingNode, depth: int) -> MarkedDict:
        try:
            self.flatten_mapping(node)  # resolve '<<' merge keys
        except yaml.MarkedYAMLError as exc:
            self.problems.append(Problem(_loc(self.display, exc.problem_mark), f"invalid YAML: {exc.problem}"))
        out = MarkedDict(loc=_loc(self.display, node.start_mark))
        for key_node, value_node in node.value:
            kloc = _loc(self.display, key_node.start_mark)
            if not isinstance(key_node, ScalarNode):
                self.problems.append(
                    Problem(kloc, "a key must be a plain name, not a list or mapping",
                            "write keys as  name: value")
                )
                continue
            key = key_node.value  # keep the key's text: 'on:' stays 'on', '1:' stays '1'
            if key in out:
                first = out.key_locs[key]
                self.problems.append(
                    Problem(
                        kloc,
                        f"duplicate key {key!r} (first given at line {first.line}, column {first.column})",
                        "remove one of them; YAML would silently keep only the last one",
                    )
                )
                continue
            out[key] = self.build(value_node, depth + 1)
            out.key_locs[key] = kloc
            out.value_locs[key] = _loc(self.display, value_node.start_mark)
            out.raw[key] = value_node.value if isinstance(value_node, ScalarNode) else None
        return out


def load_yaml_text(text: str, display: str) -> tuple[Any, list[Problem]]:
    """Parse YAML text; returns (data, problems) where problems are duplicate keys and the like.

    A syntax error raises ``SpecError``. An empty document gives ``None``.
    """
    loader = MarkedLoader(text, display)
    try:
        try:
            node = loader.get_single_node()
        except yaml.YAMLError as exc:
            raise _syntax_error(exc, display, text) from None
        if node is None:
            return None, []
        try:
            data = loader.build(node)
        except yaml.YAMLError as exc:  # constructor errors (bad timestamp, unknown tag, ...)
            raise _syntax_error(exc, display, text) from None
        return data, loader.problems
    finally:
        loader.dispose()


def read_text(path: Path, display: str) -> tuple[bytes, str]:
    """Read a file as bytes and UTF-8 text; ``SpecError`` for a missing or unreadable file."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise SpecError([Problem(Location(display), f"file not found: {display}",
                                 f"looked for {path.absolute()}")]) from None
    except IsADirectoryError:
        raise SpecError([Problem(Location(display), f"{display} is a folder, not a YAML file")]) from None
    except OSError as exc:
        raise SpecError([Problem(Location(display), f"cannot read {display}: {exc.strerror or exc}")]) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise SpecError([Problem(Location(display, line, 0), "the file is not valid UTF-8 text",
                                 "save it as UTF-8")]) from None
    return data, text


def load_yaml_file(path: str | Path, display: str | None = None) -> tuple[Any, list[Problem]]:
    """Read and parse a YAML file (see ``load_yaml_text``)."""
    path = Path(path)
    display = display if display is not None else str(path)
    _, text = read_text(path, display)
    return load_yaml_text(text, display)


# --- locations by key path ----------------------------------------------------------------


def join_path(path: str, key: str | int) -> str:
    """``join_path('maneuvers[0]', 'criteria')`` -> ``'maneuvers[0].criteria'``; ints index."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def index_locations(root: Any) -> tuple[dict[str, Location], dict[str, Location]]:
    """Flatten a marked tree into (value locations, key locations) by key path.

    Paths look like ``maneuvers[0].criteria[2].verifies[1]``; the root is ``''``.
    """
    values: dict[str, Location] = {}
    keys: dict[str, Location] = {}

    def walk(node: Any, path: str) -> None:
        if isinstance(node, MarkedDict):
            values.setdefault(path, node.loc)
            for k, v in node.items():
                p = join_path(path, k)
                keys[p] = node.key_loc(k)
                values[p] = node.value_loc(k)
                walk(v, p)
        elif isinstance(node, MarkedList):
            values.setdefault(path, node.loc)
            for i, v in enumerate(node):
                p = join_path(path, i)
                values[p] = node.item_loc(i)
                walk(v, p)

    walk(root, "")
    return values, keys


def strip_marks(node: Any) -> Any:
    """A marked tree as plain dicts and lists (for comparisons and JSON)."""
    if isinstance(node, dict):
        return {k: strip_marks(v) for k, v in node.items()}
    if isinstance(node, list):
        return [strip_marks(v) for v in node]
    return node
