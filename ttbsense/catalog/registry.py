"""One registry for every catalog kind: named, cited entries looked up by name, with the valid
names and the closest one in the error of an unknown name."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

from ttbsense.errors import require, unknown_name


class Registry(Mapping):
    """Read-only name -> entry mapping of one catalog kind.

    ``key`` names the scenario key the names come from and ``what`` what it accepts (both in
    errors); an instance of ``passes`` is returned unchanged by `lookup`; ``resolve`` turns a
    stored entry into what `lookup` returns (e.g. a convoy's vehicle names into their specs).
    """

    def __init__(self, key: str, entries: dict, passes: tuple[type, ...] = (),
                 resolve: Callable | None = None, what: str = "a catalog name"):
        self.key = key
        self.what = what
        self._entries = dict(entries)
        self._passes = passes
        self._resolve = resolve

    def __getitem__(self, name: str):
        return self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.key!r}, {len(self)} entries)"

    def lookup(self, name_or_entry):
        """The entry of a name (a spec of the registry's type passes unchanged); an unknown name
        raises ScenarioError listing the valid names and suggesting the closest."""
        if self._passes and isinstance(name_or_entry, self._passes):
            return name_or_entry
        require(isinstance(name_or_entry, str), self.key, name_or_entry, self.what)
        if name_or_entry not in self._entries:
            raise unknown_name(self.key, name_or_entry, self._entries)
        entry = self._entries[name_or_entry]
        return entry if self._resolve is None else self._resolve(entry)
