"""Safe YAML loading that keeps line/column marks (docs/design.md section 6, Tavern style).

``load_yaml_file(path, display)`` composes the node graph with a ``yaml.SafeLoader`` and builds
plain Python values from it, except that mappings become ``MarkedDict`` and sequences
``MarkedList``: ordinary ``dict`` / ``list`` subclasses that also record the ``Location`` of the
container, of every key and of every value (1-based line and column). Scalars are constructed
by PyYAML's safe constructor (so ``1`` is an int, ``0.5`` a float, ``null`` None) and their
source text is kept too (``raw``), so a title like ``No`` can be read back as the text it is.

Duplicate keys are an error (PyYAML silently keeps the last one); the keys a merge key
(``<<: *defaults``) brings in are not duplicates: the mapping's own keys override them, and of
several merged mappings (``<<: [*a, *b]``) the first wins, as YAML 1.1 merge keys specify. A
YAML syntax error becomes a ``SpecError`` whose location is the mark PyYAML reports and whose
message is its problem text.

Limits (docs/spec-schema.md, "Limits of the loader"); each is a located ``SpecError``:

- **Readable text only.** The file must be UTF-8 (a leading byte-order mark is allowed); the
  error names the line, the column and the byte that is not. Characters YAML does not allow in
  a document (NUL and the other C0/C1 control characters but tab, line feed and carriage return;
  U+FFFE, U+FFFF) are reported with their line, column and code point (``U+0000``), at most
  ``MAX_CHARACTER_PROBLEMS`` of them.
- **Bounded alias expansion.** An alias (``*name``) stands for its anchor's whole content, so
  nested aliases multiply ("billion laughs": nine aliases of nine aliases of ... a 1 kB file
  makes 10^9 nodes). The nodes reached through aliases (each visit of an anchored node after its
  first, and each key a merge key brings in through an alias) may number at most
  ``max(ALIAS_NODE_LIMIT, nodes written in the file)``: an alias can at most double the document
  (or add 100,000 nodes to a small one). Beyond that the error stands at the outermost alias
  being expanded.
- **Bounded nesting.** Mappings and lists nest at most ``MAX_DEPTH`` levels (also through
  recursive aliases such as ``&a [*a]``).

Speed: the node graph is composed from libyaml's events when PyYAML has its C extension (some
50 times faster than the pure-Python scanner; the rest of the work is linear in the number of
nodes). libyaml accepts a few documents PyYAML rejects (tabs as separators, U+FEFF inside the
text); a text containing a tab or U+FEFF, and any text libyaml rejects, is parsed by PyYAML's
own parser, so valid documents give the same values, marks and messages either way.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import re
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer, ComposerError
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.events import AliasEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from yaml.reader import Reader
from yaml.resolver import Resolver

from vdspec.errors import Location, Problem, SpecError

# libyaml's parser when PyYAML has its C extension (else the pure-Python parser does it all)
_CParser: Any
try:
    _CParser = importlib.import_module("yaml.cyaml").CParser
except (ImportError, AttributeError):  # pragma: no cover - PyYAML built without libyaml
    _CParser = None

ALIAS_NODE_LIMIT = 100_000  # nodes reached through aliases, at least (see the module docstring)
MAX_DEPTH = 200  # levels of nested mappings and lists
MAX_CHARACTER_PROBLEMS = 10  # unreadable characters reported one by one

_MERGE_TAG = "tag:yaml.org,2002:merge"
_STR_TAG = "tag:yaml.org,2002:str"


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
    ("nests deeper than", f"write the nested part flatter: vdspec reads at most {MAX_DEPTH} levels"),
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


def _excerpt(line: str, column: int, width: int = 160) -> str:
    """The line, or for a long one the part around ``column`` (0-based) with '...' for the rest."""
    if len(line) <= width:
        return line
    start = max(0, min(column - width // 2, len(line) - width))
    return ("..." if start else "") + line[start:start + width] + ("..." if start + width < len(line) else "")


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
    lines = text.splitlines() if mark is not None else []
    if mark is not None and "mapping values are not allowed" in str(exc):
        over = _over_indented(lines, mark.line)
        if over is not None:
            hint = over + "; or, if a value contains ': ', quote it, e.g. title: \"A: B\""
    if mark is not None:
        if 0 <= mark.line < len(lines):
            quoted = f"line {mark.line + 1}: {_excerpt(lines[mark.line].rstrip(), mark.column)}"
            hint = f"{hint}; {quoted}" if hint else quoted
    return SpecError([Problem(_loc(display, mark), message, hint)])


class _TooManyAliasNodes(Exception):
    """Internal: alias expansion went beyond the bound; carries the located problem."""

    def __init__(self, problem: Problem):
        super().__init__(problem.message)
        self.problem = problem


_Pair = tuple[Node, Node, "AliasEvent | None"]  # key, value, the alias of a merge that brought it


def _kind(node: Node) -> str:
    return "scalar" if isinstance(node, ScalarNode) else "sequence" if isinstance(node, SequenceNode) else "mapping"


def _key_of(node: Node) -> Any:
    """What makes two keys equal in a merge: the text of a scalar key (others never are)."""
    return node.value if isinstance(node, ScalarNode) else id(node)


def _position(parent: Node, index: Any) -> tuple[int, Any]:
    """Where a child sits in its parent: (parent, key node) in a mapping, (parent, i) in a list."""
    return (id(parent), index if isinstance(index, int) else id(index))


class _Marking:
    """Mixin of the loaders: composes with a depth bound and a record of where the aliases are,
    then builds MarkedDict / MarkedList from the node graph with a bound on alias expansion.

    Mixed into ``Composer`` + a parser + ``SafeConstructor`` + ``Resolver`` (``MarkedLoader`` with
    PyYAML's pure-Python parser, ``_FastMarkedLoader`` with libyaml's)."""

    display: str
    problems: list[Problem]

    def _init_marking(self, display: str) -> None:
        self.display = display
        self.problems = []
        self.composed = 0  # nodes written in the file (aliases not counted)
        self.alias_events: dict[tuple[int, Any], AliasEvent] = {}
        self._depth = 0
        self._seen: set[int] = set()
        self._expanded = 0  # nodes (and merged keys) reached through aliases so far
        self._alias_stack: list[AliasEvent] = []
        self._flat: dict[int, list[_Pair]] = {}
        self._flattening: set[int] = set()

    # --- composing -----------------------------------------------------------------------

    def compose_node(self, parent, index):
        if self.check_event(AliasEvent):  # type: ignore[attr-defined]
            event = self.peek_event()  # type: ignore[attr-defined]
            node = super().compose_node(parent, index)  # type: ignore[misc]
            if parent is not None and index is not None:
                self.alias_events[_position(parent, index)] = event
            return node
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                event = self.peek_event()  # type: ignore[attr-defined]
                raise ComposerError(None, None, f"the document nests deeper than {MAX_DEPTH} levels",
                                    event.start_mark)
            self.composed += 1
            return super().compose_node(parent, index)  # type: ignore[misc]
        finally:
            self._depth -= 1

    # --- building values from nodes --------------------------------------------------------

    @property
    def alias_limit(self) -> int:
        return max(ALIAS_NODE_LIMIT, self.composed)

    def _charge(self, count: int, node: Node) -> None:
        """Count ``count`` nodes reached through an alias; stop beyond the bound."""
        self._expanded += count
        if self._expanded <= self.alias_limit:
            return
        event = self._alias_stack[0] if self._alias_stack else None
        mark = event.start_mark if event is not None else node.start_mark
        name = f" (the outermost is *{event.anchor})" if event is not None else ""
        raise _TooManyAliasNodes(Problem(
            _loc(self.display, mark),
            f"the aliases of this document expand to more than {self.alias_limit:,} nodes{name}",
            "an alias (*name) repeats the whole content of its anchor (&name), so aliases of "
            "aliases multiply (a 'billion laughs' document); vdspec reads at most "
            f"max({ALIAS_NODE_LIMIT:,}, the nodes written in the file) nodes through aliases: "
            "write the repeated parts out, or alias the small pieces instead of the big ones",
        ))

    def build(self, node, depth: int = 0) -> Any:
        if depth > MAX_DEPTH:
            self.problems.append(
                Problem(_loc(self.display, node.start_mark),
                        f"YAML nesting is deeper than {MAX_DEPTH} levels (recursive alias?)",
                        "an alias (*name) inside its own anchor (&name) repeats it without end; "
                        "remove the alias or move it out of the anchored part")
            )
            return None
        aliases = self.alias_events  # none: the graph is a tree, no node is reached twice
        if aliases:
            if id(node) in self._seen:
                self._charge(1, node)
            else:
                self._seen.add(id(node))
        if isinstance(node, MappingNode):
            return self._build_mapping(node, depth)
        if isinstance(node, SequenceNode):
            display = self.display
            out = MarkedList(loc=_loc(display, node.start_mark))
            locs, raw = out.item_locs, out.raw
            for i, item in enumerate(node.value):
                out.append(self._build_child(node, i, item, depth) if aliases else self.build(item, depth + 1))
                mark = item.start_mark
                locs.append(Location(display, mark.line + 1, mark.column + 1))
                raw.append(item.value if isinstance(item, ScalarNode) else None)
            return out
        if node.tag == _STR_TAG and isinstance(node, ScalarNode):
            return node.value  # what the safe constructor makes of a text, without its bookkeeping
        return self._scalar(node)

    def _build_child(self, parent: Node, index: Any, node: Node, depth: int,
                     via: AliasEvent | None = None) -> Any:
        event = via or self.alias_events.get(_position(parent, index))
        if event is None:
            return self.build(node, depth + 1)
        self._alias_stack.append(event)
        try:
            return self.build(node, depth + 1)
        finally:
            self._alias_stack.pop()

    def _scalar(self, node: Node) -> Any:
        try:
            return self.construct_object(node, deep=True)  # type: ignore[attr-defined]
        except yaml.YAMLError:
            raise
        except (ValueError, TypeError, KeyError, AttributeError, OverflowError) as exc:
            # e.g. a timestamp that is no date (2024-02-30), !!int abc, !!bool maybe
            self.recursive_objects.pop(node, None)  # type: ignore[attr-defined]
            tag = node.tag.rsplit(":", 1)[-1]
            detail = f": {exc}" if isinstance(exc, ValueError) and str(exc) else ""
            self.problems.append(Problem(
                _loc(self.display, node.start_mark),
                f"cannot read {node.value!r} as a YAML {tag}{detail}",
                "correct the value, or quote it (without a !!tag) to keep it as text",
            ))
            return None

    def _merge_sources(self, node: MappingNode, key_node: Node, value_node: Node):
        """The mappings a merge key's value names, first (winning) first, with the alias of each."""
        if isinstance(value_node, MappingNode):
            return [(value_node, self.alias_events.get(_position(node, key_node)))]
        if isinstance(value_node, SequenceNode):
            out = []
            for i, sub in enumerate(value_node.value):
                if not isinstance(sub, MappingNode):
                    raise ConstructorError("while constructing a mapping", node.start_mark,
                                           f"expected a mapping for merging, but found {_kind(sub)}",
                                           sub.start_mark)
                out.append((sub, self.alias_events.get(_position(value_node, i))))
            return out
        raise ConstructorError("while constructing a mapping", node.start_mark,
                               f"expected a mapping or list of mappings for merging, but found "
                               f"{_kind(value_node)}", value_node.start_mark)

    def _pairs(self, node: MappingNode, depth: int = 0) -> list[_Pair]:
        """The (key, value, alias it came through) pairs of a mapping with its merge keys
        resolved, as PyYAML's ``flatten_mapping`` orders them (merged pairs first, then the
        mapping's own; of equal keys the later wins), without changing the node graph."""
        for k, _ in node.value:
            if k.tag == _MERGE_TAG:
                break
        else:  # no merge key: the mapping's own pairs
            return [(k, v, None) for k, v in node.value]
        cached = self._flat.get(id(node))
        if cached is not None:
            return cached
        if id(node) in self._flattening:
            raise ConstructorError("while constructing a mapping", node.start_mark,
                                   "a merge key (<<) merges this mapping into itself", node.start_mark)
        if depth > MAX_DEPTH:
            raise ConstructorError("while constructing a mapping", node.start_mark,
                                   f"merge keys (<<) chain more than {MAX_DEPTH} mappings", node.start_mark)
        self._flattening.add(id(node))
        try:
            merged: list[_Pair] = []
            own = [(k, v, None) for k, v in node.value if k.tag != _MERGE_TAG]
            # of several '<<' keys the last counts (PyYAML >= 6.0.3)
            key_node, value_node = [(k, v) for k, v in node.value if k.tag == _MERGE_TAG][-1]
            for source, event in reversed(self._merge_sources(node, key_node, value_node)):
                pairs = self._pairs(source, depth + 1)
                if event is not None:
                    self._alias_stack.append(event)
                    try:
                        self._charge(len(pairs), node)
                    finally:
                        self._alias_stack.pop()
                merged.extend((k, v, event or via) for k, v, via in pairs)
        finally:
            self._flattening.discard(id(node))
        # like a dict filled in this order: of equal keys the later wins, at the place of the first;
        # the mapping's own keys override the merged ones (their repeats are reported as duplicates)
        result: list[_Pair] = []
        place: dict[Any, int] = {}
        for pair in merged:
            key = _key_of(pair[0])
            if key in place:
                result[place[key]] = pair
            else:
                place[key] = len(result)
                result.append(pair)
        overridden: set[Any] = set()
        for pair in own:
            key = _key_of(pair[0])
            if key in place and key not in overridden:
                result[place[key]] = pair
                overridden.add(key)
            else:
                result.append(pair)
                place.setdefault(key, len(result) - 1)
                overridden.add(key)
        self._flat[id(node)] = result
        return result

    def _build_mapping(self, node: MappingNode, depth: int) -> MarkedDict | None:
        out = MarkedDict(loc=_loc(self.display, node.start_mark))
        try:
            pairs = self._pairs(node)
        except yaml.MarkedYAMLError as exc:
            self.problems.append(Problem(_loc(self.display, exc.problem_mark), f"invalid YAML: {exc.problem}"))
            pairs = [(k, v, None) for k, v in node.value if k.tag != _MERGE_TAG]
        display, aliases = self.display, self.alias_events
        key_locs, value_locs, raw = out.key_locs, out.value_locs, out.raw
        for key_node, value_node, via in pairs:
            mark = key_node.start_mark
            kloc = Location(display, mark.line + 1, mark.column + 1)
            if not isinstance(key_node, ScalarNode):
                self.problems.append(
                    Problem(kloc, "a key must be a plain name, not a list or mapping",
                            "write keys as  name: value")
                )
                continue
            key = key_node.value  # keep the key's text: 'on:' stays 'on', '1:' stays '1'
            if key in out:  # merged keys are unique and not among the mapping's own: both given here
                first = out.key_locs[key]
                self.problems.append(
                    Problem(
                        kloc,
                        f"duplicate key {key!r} (first given at line {first.line}, column {first.column})",
                        "remove one of them; YAML would silently keep only the last one",
                    )
                )
                continue
            if aliases or via is not None:
                out[key] = self._build_child(node, key_node, value_node, depth, via)
            else:
                out[key] = self.build(value_node, depth + 1)
            key_locs[key] = kloc
            mark = value_node.start_mark
            value_locs[key] = Location(display, mark.line + 1, mark.column + 1)
            raw[key] = value_node.value if isinstance(value_node, ScalarNode) else None
        return out


class MarkedLoader(_Marking, yaml.SafeLoader):
    """SafeLoader (pure-Python parser) that builds MarkedDict / MarkedList from the node graph."""

    def __init__(self, stream, display: str):
        yaml.SafeLoader.__init__(self, stream)
        self._init_marking(display)


if _CParser is not None:
    class _FastMarkedLoader(_Marking, Composer, _CParser, SafeConstructor, Resolver):
        """The same on libyaml's events (composed and built in Python as above)."""

        def __init__(self, stream, display: str):
            _CParser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            self._init_marking(display)
else:  # pragma: no cover - PyYAML built without libyaml
    _FastMarkedLoader = None  # type: ignore[assignment,misc]

# texts libyaml reads differently from PyYAML (it allows tabs as separators where PyYAML does
# not; it does not count U+FEFF in columns): these go to PyYAML's parser
_PURE_ONLY = re.compile("[\t\ufeff]")
_LINE_BREAK = re.compile("\r\n|[\r\n\x85\u2028\u2029]")
_CONTROL_NAMES = {0x00: "NUL", 0x07: "BEL", 0x08: "BACKSPACE", 0x0B: "VERTICAL TAB", 0x0C: "FORM FEED",
                  0x1A: "SUBSTITUTE", 0x1B: "ESCAPE", 0x7F: "DELETE", 0xFFFE: "a noncharacter",
                  0xFFFF: "a noncharacter"}


def _line_column(text: str, pos: int) -> tuple[int, int]:
    """1-based line and column of ``text[pos]``, counting line breaks as YAML does."""
    line, start = 1, 0
    for m in _LINE_BREAK.finditer(text, 0, pos):
        line, start = line + 1, m.end()
    return line, pos - start + 1


def unreadable_characters(text: str, display: str) -> list[Problem]:
    """The characters YAML does not allow in a document (NUL, other control characters), located."""
    found = list(zip(range(MAX_CHARACTER_PROBLEMS + 1), Reader.NON_PRINTABLE.finditer(text), strict=False))
    problems: list[Problem] = []
    for n, match in found:
        line, column = _line_column(text, match.start())
        if n == MAX_CHARACTER_PROBLEMS:
            rest = sum(1 for _ in Reader.NON_PRINTABLE.finditer(text, match.start()))
            problems.append(Problem(Location(display, line, column),
                                    f"and {rest} more unreadable character(s) from here on",
                                    "the file may not be text at all, or not UTF-8 text"))
            break
        code = ord(match.group())
        name = _CONTROL_NAMES.get(code, "a control character")
        start = text.rfind("\n", 0, match.start()) + 1
        end = text.find("\n", match.start())
        shown = text[start: end if end >= 0 else len(text)][:200].encode("unicode_escape").decode("ascii")
        hint = ("a NUL in a text file usually means it was saved as UTF-16 or is not text; save it "
                "as UTF-8" if code == 0 else
                "delete it (it often comes from copying out of a PDF or a word processor); to have it "
                f"in a value, write the escape \"\\u{code:04X}\" inside double quotes")
        problems.append(Problem(Location(display, line, column),
                                f"unreadable character U+{code:04X} ({name}) at line {line}, column "
                                f"{column}: YAML does not allow it in a document",
                                f"{hint}; line {line}: {shown}"))
    return problems


def _compose(text: str, display: str) -> tuple[Node | None, _Marking]:
    """The node graph (libyaml when it reads the text as PyYAML would, else PyYAML's parser)."""
    if _FastMarkedLoader is not None and not _PURE_ONLY.search(text):
        fast = _FastMarkedLoader(text, display)
        try:
            return fast.get_single_node(), fast
        except yaml.YAMLError:
            fast.dispose()  # PyYAML's parser below gives the message (and its verdict)
    try:
        loader = MarkedLoader(text, display)
    except yaml.YAMLError as exc:
        raise _syntax_error(exc, display, text) from None
    try:
        return loader.get_single_node(), loader
    except yaml.YAMLError as exc:
        loader.dispose()
        raise _syntax_error(exc, display, text) from None


def load_yaml_text(text: str, display: str) -> tuple[Any, list[Problem]]:
    """Parse YAML text; returns (data, problems) where problems are duplicate keys and the like.

    A syntax error, an unreadable character and alias expansion beyond the bound raise
    ``SpecError``. An empty document gives ``None``.
    """
    unreadable = unreadable_characters(text, display)
    if unreadable:
        raise SpecError(unreadable)
    with collector_paused():
        node, loader = _compose(text, display)
        try:
            if node is None:
                return None, []
            try:
                data = loader.build(node)
            except yaml.YAMLError as exc:  # constructor errors (bad timestamp, unknown tag, ...)
                raise _syntax_error(exc, display, text) from None
            except _TooManyAliasNodes as exc:
                raise SpecError([exc.problem]) from None
            return data, loader.problems
        finally:
            loader.dispose()  # type: ignore[attr-defined]


@contextlib.contextmanager
def collector_paused():
    """The cyclic garbage collector off while the node graph and the values are made: they are
    trees of fresh containers, nothing to collect, and the collector's passes over them took a
    third of the time of a large document."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _not_utf8_hint(data: bytes, start: int) -> str:
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return "the file starts with a UTF-16 byte-order mark: it was saved as UTF-16; save it as UTF-8"
    byte = data[start]
    hint = f"byte 0x{byte:02X} is not UTF-8"
    if byte >= 0x80:
        as_latin = bytes([byte]).decode("cp1252", errors="replace")
        if as_latin != "\ufffd":
            hint += f" (in Latin-1/Windows-1252 it would be {as_latin!r}: the file may be saved in that encoding)"
    return hint + "; save the file as UTF-8"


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
        line_start = data.rfind(b"\n", 0, exc.start) + 1
        bom = 3 if line == 1 and data.startswith(b"\xef\xbb\xbf") else 0
        column = len(data[line_start + bom: exc.start].decode("utf-8", errors="replace")) + 1
        raise SpecError([Problem(Location(display, line, column), "the file is not valid UTF-8 text",
                                 f"{_not_utf8_hint(data, exc.start)} (line {line}, column {column})")]) from None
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
