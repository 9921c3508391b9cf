"""Build-time repair of pythonfmu 0.7's Linux export library: a write into freed memory at exit.

Every PythonFMU's ``binaries/linux64/<model>.so`` keeps its interpreter owner in a static
``std::shared_ptr<PyState> pyState`` and also resets it from a library destructor
(``__attribute__((destructor)) onLibraryUnload`` -> ``finalizePythonInterpreter`` ->
``pyState = nullptr``). The library has STB_GNU_UNIQUE symbols, so ``dlclose`` never unloads
it and both run at process exit, in this order (glibc: ``exit`` runs the ``__cxa_atexit``
list, then ``_dl_fini`` runs the libraries' destructors):

1. the static ``~shared_ptr`` releases and frees the control block (128 bytes), but, as a
   destructor, leaves its pointer in ``pyState``;
2. ``finalizePythonInterpreter`` resets ``pyState`` and so decrements the use count at offset
   8 of the freed block: one write into freed heap memory per FMU library loaded.

When the freed block sits in one of glibc's doubly linked bins, offset 8 is its ``bk`` link,
and a later ``free`` at exit aborts with "corrupted double-linked list" (see
docs/reliability.md). The reset in step 2 is redundant: step 1 already destroyed the
``PyState`` (which finalizes the interpreter only where pythonfmu started it; behind ehst's
native loader, :mod:`ehst.fmi.native`, it never does: in a host without Python the loader
starts the interpreter, and nobody finalizes it). Both still run at every exit, so the
build turns ``finalizePythonInterpreter`` into an immediate return: one byte, at the address
the library's dynamic symbol table gives, after checking that the bytes there are the ones
of the known pythonfmu 0.7 build. The Windows DLL resets ``pyState`` from ``DllMain`` before
the C runtime runs static destructors, the safe order, and is left as it is.
"""

from __future__ import annotations

import struct

from ..errors import EhstError

SYMBOL = b"finalizePythonInterpreter"
#: endbr64; push %rbp; pxor %xmm0,%xmm0: the function's first bytes in pythonfmu 0.7.0
ORIGINAL_ENTRY = bytes.fromhex("f30f1efa55660fefc0")
#: endbr64 kept (the PLT jumps here), then ret
PATCHED_ENTRY = bytes.fromhex("f30f1efac3660fefc0")


class ExitPatchError(ValueError, EhstError):
    """A library that is not the known pythonfmu 0.7 export library (the message says why)."""


def _sections(elf: bytes) -> list[tuple]:
    """Section headers (name, type, flags, addr, offset, size, link, info, align, entsize)."""
    if elf[:4] != b"\x7fELF" or elf[4] != 2 or elf[5] != 1:
        raise ExitPatchError("not a little-endian 64-bit ELF file")
    shoff, = struct.unpack_from("<Q", elf, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", elf, 0x3A)
    return [struct.unpack_from("<IIQQQQIIQQ", elf, shoff + k * shentsize) for k in range(shnum)]


def _find_symbol(elf: bytes, name: bytes, table_type: int) -> tuple[int, int] | None:
    """(section index, value) of a defined symbol in the table of ``table_type``, or None."""
    sections = _sections(elf)
    for table in (s for s in sections if s[1] == table_type):
        strtab = sections[table[6]]
        for k in range(table[5] // table[9]):
            st_name, _, _, st_shndx, st_value, _ = struct.unpack_from(
                "<IBBHQQ", elf, table[4] + k * table[9])
            start = strtab[4] + st_name
            if st_shndx != 0 and elf[start:elf.index(b"\0", start)] == name:
                return st_shndx, st_value
    return None


def symbol_value(elf: bytes, name: bytes) -> int:
    """Address of symbol ``name`` relative to the library's load address (dynamic symbols
    first, then the full symbol table of an unstripped library)."""
    found = _find_symbol(elf, name, 11) or _find_symbol(elf, name, 2)  # DYNSYM, SYMTAB
    if found is None:
        raise ExitPatchError(f"no symbol {name.decode()}")
    return found[1]


def symbol_file_offset(elf: bytes, name: bytes) -> int:
    """File offset of the code of dynamic symbol ``name`` in an x86-64 ELF shared library."""
    found = _find_symbol(elf, name, 11)  # SHT_DYNSYM
    if found is None:
        raise ExitPatchError(f"no dynamic symbol {name.decode()}")
    section = _sections(elf)[found[0]]
    return section[4] + found[1] - section[3]


def is_patched(library: bytes) -> bool:
    """True if ``library`` is pythonfmu's export library with the exit reset disabled."""
    try:
        offset = symbol_file_offset(library, SYMBOL)
    except (ExitPatchError, struct.error, ValueError):
        return False
    return library[offset:offset + len(PATCHED_ENTRY)] == PATCHED_ENTRY


def patch_exit_reset(library: bytes) -> bytes:
    """``library`` with ``finalizePythonInterpreter`` returning at once (idempotent).

    ExitPatchError if the function does not start with the bytes of pythonfmu 0.7.0 (another
    pythonfmu version: its fix must be checked again, not patched blindly).
    """
    offset = symbol_file_offset(library, SYMBOL)
    entry = library[offset:offset + len(ORIGINAL_ENTRY)]
    if entry == PATCHED_ENTRY:
        return library
    if entry != ORIGINAL_ENTRY:
        raise ExitPatchError(f"{SYMBOL.decode()} starts with {entry.hex()}, not the pythonfmu "
                             f"0.7.0 code {ORIGINAL_ENTRY.hex()}: check its exit order again")
    return library[:offset] + PATCHED_ENTRY + library[offset + len(PATCHED_ENTRY):]
