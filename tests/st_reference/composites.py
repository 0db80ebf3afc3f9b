"""Arrays of any number of dimensions, structs and their initial values, for the
reference (IEC 61131-3 6.4.4, Beckhoff Infosys "ARRAY", "Structure"):

* ``ARRAY[l1..h1, l2..h2] OF T`` is held as nested lists, the first index outermost;
  its initial list ``[1, 2, 3(0)]`` fills the elements row by row (the last index
  fastest), ``n(v)`` is ``n`` times ``v``, elements left out keep ``T``'s initial value.
* A struct is a dict of its fields; ``(a := 1, s := (x := 2))`` sets the fields it
  names, the others keep the values the type declares (or their type's initial value).
"""

from __future__ import annotations

from dataclasses import dataclass

#: A parsed initial value: a literal's text, a list of (count, item), or named fields.
InitTree = str | list[tuple[int, "InitTree"]] | dict[str, "InitTree"]


def split_dims(t: str) -> tuple[list[tuple[int, int]], str] | None:
    """``([(l1, h1), ...], element type)`` of ``ARRAY[l1..h1, ...] OF T``; None for any
    other type."""
    if not t.startswith("ARRAY["):
        return None
    bounds, _, elem = t[len("ARRAY["):].partition("] OF ")
    dims = []
    for part in bounds.split(","):
        lo, _, hi = part.partition("..")
        dims.append((int(lo), int(hi)))
    return dims, elem


@dataclass
class _Reader:
    text: str
    at: int = 0

    def peek(self) -> str:
        return self.text[self.at] if self.at < len(self.text) else ""

    def expect(self, s: str) -> None:
        if not self.text.startswith(s, self.at):
            raise ValueError(f"internal: {s!r} expected at {self.at} in {self.text!r}")
        self.at += len(s)

    def skip_spaces(self) -> None:
        while self.peek() == " ":
            self.at += 1

    def atom(self) -> str:
        """A literal's text, to the next ``,`` ``)`` ``]`` outside quotes."""
        start, quoted = self.at, False
        while self.at < len(self.text):
            c = self.text[self.at]
            if c == "'":
                quoted = not quoted
            elif not quoted and c in ",)](":
                break
            self.at += 1
        return self.text[start:self.at].strip()

    def value(self) -> InitTree:
        self.skip_spaces()
        if self.peek() == "[":
            self.at += 1
            items: list[tuple[int, InitTree]] = []
            while True:
                self.skip_spaces()
                if self.peek() == "(":  # a struct as an element
                    items.append((1, self.value()))
                else:
                    text = self.atom()
                    if self.peek() == "(":  # n(v)
                        self.at += 1
                        inner = self.value()
                        self.expect(")")
                        items.append((int(text), inner))
                    else:
                        items.append((1, text))
                self.skip_spaces()
                if self.peek() == "]":
                    self.at += 1
                    return items
                self.expect(",")
        if self.peek() == "(":
            self.at += 1
            fields: dict[str, InitTree] = {}
            while True:
                self.skip_spaces()
                start = self.at
                while self.peek().isalnum() or self.peek() == "_":
                    self.at += 1
                name = self.text[start:self.at]
                self.skip_spaces()
                self.expect(":=")
                fields[name] = self.value()
                self.skip_spaces()
                if self.peek() == ")":
                    self.at += 1
                    return fields
                self.expect(",")
        return self.atom()


def parse_init(text: str) -> InitTree:
    """The tree of an initial value as written."""
    reader = _Reader(text)
    tree = reader.value()
    if reader.at != len(text):
        raise ValueError(f"internal: {text!r} read to {reader.at} only")
    return tree


def flat_items(items: list[tuple[int, InitTree]]) -> list[InitTree]:
    """The elements an initial list gives, ``n(v)`` repeated."""
    out: list[InitTree] = []
    for count, item in items:
        out += [item] * count
    return out
