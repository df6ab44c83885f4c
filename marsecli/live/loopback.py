"""liblsl's sockets held to the loopback interface.

liblsl has no setting for the address its outlets' data (TCP) and service (UDP) servers bind,
nor its resolver's reply socket: it binds them on every interface (its ``ListenAddress`` covers
the multicast responder only). :func:`hold_to_loopback` therefore redirects liblsl's own calls
of ``bind``, ``connect`` and ``sendto`` (its entries in the library's table of imported
functions, found through the dynamic loader's link map) to functions that keep every IPv4 or
IPv6 socket it uses on the loopback interface: a bind's address becomes 127.0.0.1 (or ::1), a
socket not yet bound is bound there before it connects or sends, and a connection or datagram
to any other address fails as unreachable. Nothing liblsl opens can then be reached from, or
reach, another machine. This needs a 64-bit ELF system (Linux) with glibc's ``dlinfo``;
elsewhere it refuses, in one line, to let liblsl start.
"""

import ctypes
import errno
import functools
import mmap
import socket
import sys
from collections.abc import Callable

from marsecli.errors import InputError

__all__ = ["hold_to_loopback"]

_RTLD_DI_LINKMAP = 2
#: The tags of the dynamic section's entries marse reads.
_DT = {"pltrelsz": 2, "strtab": 5, "symtab": 6, "rela": 7, "relasz": 8, "pltrel": 20, "jmprel": 23}
#: The functions of libc that liblsl is made to call through marse (:func:`_make_hooks`).
_HOOKED = ("bind", "connect", "sendto")
_PLT = ("pltrelsz", "strtab", "symtab", "jmprel")  # the entries marse needs
_RELA = 24  # bytes of an Elf64_Rela
_SYM = 24  # bytes of an Elf64_Sym
_LOOPBACK = {
    socket.AF_INET: (4, socket.inet_pton(socket.AF_INET, "127.0.0.1")),
    socket.AF_INET6: (8, socket.inet_pton(socket.AF_INET6, "::1")),
}
_SOCKADDR = 128  # bytes of a sockaddr_storage
_PROTECT_RW = 3  # PROT_READ | PROT_WRITE


class _LinkMap(ctypes.Structure):
    _fields_ = [("l_addr", ctypes.c_size_t), ("l_name", ctypes.c_char_p), ("l_ld", ctypes.c_void_p)]


_BIND = ctypes.CFUNCTYPE(
    ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.c_uint32, use_errno=True
)
_CONNECT = _BIND
_SENDTO = ctypes.CFUNCTYPE(
    ctypes.c_ssize_t, ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int,
    ctypes.c_void_p, ctypes.c_uint32, use_errno=True,
)  # fmt: skip
_GETSOCKNAME = ctypes.CFUNCTYPE(
    ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32), use_errno=True
)
_held: list = []  # the functions liblsl now calls (kept alive) once held


def _refuse(why: str) -> InputError:
    return InputError(
        f"liblsl would serve the streams on every network interface here ({why}); marse streams "
        "LSL only on Linux, where it holds liblsl to the loopback interface"
    )


def _libc(name: str, prototype):
    return prototype((name, ctypes.CDLL(None, use_errno=True)))


def _sockaddr(address: int, length: int) -> tuple[int, ctypes.Array]:
    """The family of the sockaddr at ``address`` and a copy of it (room for any family)."""
    return (
        ctypes.c_ushort.from_address(address).value,
        ctypes.create_string_buffer(ctypes.string_at(address, min(length, _SOCKADDR)), _SOCKADDR),
    )


def _on_loopback(family: int, sockaddr: ctypes.Array) -> bool:
    """Whether the IPv4 or IPv6 ``sockaddr`` is on a loopback address."""
    at, loopback = _LOOPBACK[family]
    address = sockaddr.raw[at : at + len(loopback)]
    return address[:1] == b"\x7f" if family == socket.AF_INET else address == loopback


def _to_loopback(family: int, sockaddr: ctypes.Array) -> ctypes.Array:
    """``sockaddr`` (IPv4 or IPv6) with its address replaced by the loopback one."""
    at, loopback = _LOOPBACK[family]
    ctypes.memmove(ctypes.addressof(sockaddr) + at, loopback, len(loopback))
    return sockaddr


def _refused(call: Callable[..., int]) -> Callable[..., int]:
    """``call``, failing with EACCES (-1) instead of raising: an exception in a function liblsl
    calls must not pass for success."""

    @functools.wraps(call)
    def guarded(*args) -> int:
        try:
            return call(*args)
        except BaseException:
            ctypes.set_errno(errno.EACCES)
            return -1

    return guarded


def _make_hooks() -> dict[str, ctypes._CFuncPtr]:
    """The functions liblsl calls instead of libc's ``bind``, ``connect`` and ``sendto``."""
    bind = _libc("bind", _BIND)
    connect = _libc("connect", _CONNECT)
    sendto = _libc("sendto", _SENDTO)
    getsockname = _libc("getsockname", _GETSOCKNAME)

    def unreachable() -> int:
        ctypes.set_errno(errno.ENETUNREACH)
        return -1

    def bound(fd: int) -> bool:
        """Whether ``fd`` is bound to loopback (bound there now if it was not bound), or is not
        an IP socket."""
        name = ctypes.create_string_buffer(_SOCKADDR)
        size = ctypes.c_uint32(_SOCKADDR)
        if getsockname(fd, name, ctypes.byref(size)) != 0:
            return False
        family = ctypes.c_ushort.from_buffer(name).value
        if family not in _LOOPBACK:
            return True
        if name.raw[2:4] != b"\0\0":  # a port: bound already
            return _on_loopback(family, name)
        return bind(fd, _to_loopback(family, name), size.value) == 0

    @_refused
    def on_bind(fd: int, address: int, length: int) -> int:
        family, copy = _sockaddr(address, length)
        if family in _LOOPBACK and not _on_loopback(family, copy):
            return bind(fd, _to_loopback(family, copy), length)
        return bind(fd, address, length)

    @_refused
    def on_connect(fd: int, address: int, length: int) -> int:
        family, copy = _sockaddr(address, length)
        if family in _LOOPBACK and not (_on_loopback(family, copy) and bound(fd)):
            return unreachable()
        return connect(fd, address, length)

    @_refused
    def on_sendto(fd: int, buffer: int, size: int, flags: int, address: int, length: int) -> int:
        if address:
            family, copy = _sockaddr(address, length)
            if family in _LOOPBACK and not (_on_loopback(family, copy) and bound(fd)):
                return unreachable()
        return sendto(fd, buffer, size, flags, address, length)

    return {
        "bind": _BIND(on_bind),
        "connect": _CONNECT(on_connect),
        "sendto": _SENDTO(on_sendto),
    }


def _imports(library: ctypes.CDLL) -> dict[str, list[int]]:
    """The addresses of the table entries through which ``library`` calls the functions it
    imports, by function name: its PLT slots, and its GOT entries (a call compiled without the
    PLT) that hold the function's address."""
    dlinfo = ctypes.CDLL(None).dlinfo
    link = ctypes.POINTER(_LinkMap)()
    if dlinfo(ctypes.c_void_p(library._handle), _RTLD_DI_LINKMAP, ctypes.byref(link)) != 0:
        raise _refuse("the dynamic loader does not describe liblsl")
    base = link.contents.l_addr
    dynamic, tags = link.contents.l_ld, {}
    while (tag := ctypes.c_int64.from_address(dynamic).value) != 0:
        tags[tag] = ctypes.c_uint64.from_address(dynamic + 8).value
        dynamic += 16
    if tags.get(_DT["pltrel"]) != _DT["rela"] or not all(tags.get(_DT[k]) for k in _PLT):
        raise _refuse("liblsl's import table is not of the kind marse reads")

    def address(tag: int) -> int:  # glibc relocates these entries in place on most machines
        return tags[tag] if tags[tag] >= base else base + tags[tag]

    strtab, symtab = address(_DT["strtab"]), address(_DT["symtab"])
    libc = ctypes.CDLL(None)
    slots: dict[str, list[int]] = {}
    tables = [(address(_DT["jmprel"]), tags[_DT["pltrelsz"]], True)]
    if _DT["rela"] in tags and _DT["relasz"] in tags:
        tables.append((address(_DT["rela"]), tags[_DT["relasz"]], False))
    for start, size, plt in tables:
        for entry in range(start, start + size, _RELA):
            slot = base + ctypes.c_uint64.from_address(entry).value
            symbol = symtab + (ctypes.c_uint64.from_address(entry + 8).value >> 32) * _SYM
            name = ctypes.string_at(strtab + ctypes.c_uint32.from_address(symbol).value).decode()
            if name in _HOOKED and (plt or _points_to(slot, getattr(libc, name))):
                slots.setdefault(name, []).append(slot)
    return slots


def _address_of(function: ctypes._CFuncPtr) -> int | None:
    return ctypes.cast(function, ctypes.c_void_p).value


def _points_to(slot: int, function: ctypes._CFuncPtr) -> bool:
    """Whether the pointer at ``slot`` is ``function``'s address."""
    return ctypes.c_void_p.from_address(slot).value == _address_of(function)


def hold_to_loopback(library: ctypes.CDLL) -> None:
    """Hold every socket ``library`` (liblsl, before its first use) binds or uses to the
    loopback interface (module docstring); an :class:`InputError` where this cannot be done."""
    if _held:
        return
    if not sys.platform.startswith("linux") or ctypes.sizeof(ctypes.c_void_p) != 8:
        raise _refuse(f"{sys.platform} is not a 64-bit Linux")
    try:
        slots = _imports(library)
    except AttributeError:  # a C library without dlinfo
        raise _refuse("the C library has no dlinfo") from None
    hooks = _make_hooks()
    if not set(slots) <= set(hooks) or "bind" not in slots:
        raise _refuse("liblsl does not call bind through its import table")
    mprotect = ctypes.CDLL(None).mprotect
    mprotect.argtypes = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int)
    page = mmap.PAGESIZE
    for name, places in slots.items():
        for slot in places:
            if mprotect(slot - slot % page, page, _PROTECT_RW) != 0:
                raise _refuse("liblsl's import table cannot be written")
            ctypes.c_void_p.from_address(slot).value = _address_of(hooks[name])
    _held.extend(hooks.values())
