"""Reading a settings file's YAML safely: plain data, no aliases, no duplicate keys, a bounded size.

``yaml.safe_load`` already refuses ``!!python`` tags, but it still expands
anchors and aliases: a few lines of nested aliases (a "billion laughs") become
gigabytes once the value is used, and an alias to itself becomes a structure
that never ends. Settings never need them, so an alias is an error here.
It also keeps the last of two equal keys without a word (``width: 5mm`` twice,
the first silently lost); here that is an error naming both lines.
"""

from __future__ import annotations

import yaml

from ..errors import ConfigError

#: a settings file larger than this is not a settings file
MAX_BYTES = 1 << 20


class _NoAliasLoader(yaml.SafeLoader):
    """SafeLoader that refuses aliases (``*name``)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.constructor.ConstructorError(
                None, None, "YAML aliases (*name) are not allowed in settings; write the value out",
                event.start_mark)
        return super().compose_node(parent, index)


def _refuse_duplicates(root: yaml.Node, where: str) -> None:
    """ConfigError 'FILE: dotted.key: given twice (lines a and b)' for the first repeated key."""
    stack: list[tuple[yaml.Node, str]] = [(root, "")]
    while stack:
        node, path = stack.pop()
        if isinstance(node, yaml.SequenceNode):
            stack.extend((item, f"{path}[{i}]") for i, item in enumerate(node.value))
        if not isinstance(node, yaml.MappingNode):
            continue
        seen: dict[tuple[str, str], int] = {}
        for key_node, value_node in node.value:
            name = key_node.value if isinstance(key_node, yaml.ScalarNode) else "(a key that is not a name)"
            dotted = f"{path}.{name}" if path else str(name)
            line = key_node.start_mark.line + 1
            ident = (key_node.tag, str(name))
            if ident in seen:
                raise ConfigError(f"{where}: {dotted}: given twice (lines {seen[ident]} and {line}); keep one")
            seen[ident] = line
            stack.append((value_node, dotted))


def load_yaml(text: str, where: str):
    """The data of one YAML document; ConfigError naming `where` (and the line) otherwise."""
    if len(text) > MAX_BYTES:
        raise ConfigError(f"{where}: {len(text)} characters is too large for a settings file "
                          f"(at most {MAX_BYTES})")
    loader = _NoAliasLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _refuse_duplicates(node, where)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        marked = isinstance(exc, yaml.MarkedYAMLError)
        mark = exc.problem_mark if marked else None
        at = f" at line {mark.line + 1}" if mark is not None else ""
        problem = (exc.problem if marked else None) or (str(exc).splitlines() or ["unreadable"])[0]
        raise ConfigError(f"{where}: not valid YAML{at} ({problem})") from None
    except RecursionError:
        raise ConfigError(f"{where}: nested too deeply") from None
    except ValueError:
        # Python refuses to turn a 5000-digit number into an int: no setting is that long
        raise ConfigError(f"{where}: not valid settings: a number with thousands of digits") from None
    finally:
        loader.dispose()
