"""liblsl's sockets held to the loopback interface.

liblsl has no setting for the address its outlets' data (TCP) and service (UDP) servers bind,
nor its resolver's reply socket: it binds them on every interface (its ``ListenAddress`` covers
the multicast responder only). :func:`hold_to_loopback` therefore redirects liblsl's own calls
of ``bind``, ``connect`` and ``sendto`` (its entries in the library's table of imported
functions, found through the dynamic loader's link map) to functions that bind every IPv4 or
IPv6 socket it uses to the loopback address: a bind's address becomes 127.0.0.1 (or ::1), and
a socket not yet bound is bound there before it connects or sends. Nothing liblsl opens can then
be reached from, or reach, another machine. This needs an ELF system (Linux) with glibc's
``dlinfo``; elsewhere it refuses, in one line, to let liblsl start.
"""

import ctypes
import mmap
import socket
import sys

from marsecli.errors import InputError

__all__ = ["hold_to_loopback"]

_RTLD_DI_LINKMAP = 2
_DT = {"pltrelsz": 2, "strtab": 5, "symtab": 6, "pltrel": 20, "jmprel": 23}
_DT_RELA = 7
_RELA = 24  # bytes of an Elf64_Rela
_SYM = 24  # bytes of an Elf64_Sym
_LOOPBACK = {
    socket.AF_INET: (4, socket.inet_pton(socket.AF_INET, "127.0.0.1")),
    socket.AF_INET6: (8, socket.inet_pton(socket.AF_INET6, "::1")),
}
_NETWORK = {socket.AF_INET: bytes([127]), socket.AF_INET6: bytes(15) + b"\x01"}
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


def _is_loopback(family: int, address: bytes) -> bool:
    """Whether ``address`` (the packed IP of a sockaddr of ``family``) is a loopback one."""
    if family == socket.AF_INET:
        return address[:1] == _NETWORK[family]
    return address == _NETWORK[family]


def _rewritten(address: int, length: int) -> ctypes.Array | None:
    """A copy of the IPv4 or IPv6 sockaddr at ``address`` on the loopback address, or None when
    it is of another family or already on loopback."""
    family = ctypes.c_ushort.from_address(address).value
    if family not in _LOOPBACK or length > _SOCKADDR:
        return None
    at, loopback = _LOOPBACK[family]
    copy = ctypes.create_string_buffer(ctypes.string_at(address, length), _SOCKADDR)
    if _is_loopback(family, copy.raw[at : at + len(loopback)]):
        return None
    ctypes.memmove(ctypes.addressof(copy) + at, loopback, len(loopback))
    return copy


def _make_hooks() -> dict[str, ctypes._CFuncPtr]:
    bind = _libc("bind", _BIND)
    connect = _libc("connect", _CONNECT)
    sendto = _libc("sendto", _SENDTO)
    getsockname = _libc("getsockname", _GETSOCKNAME)

    def bound_on_loopback(fd: int) -> None:
        """Bind ``fd`` to the loopback address (any port) if it is an IP socket not yet bound."""
        name = ctypes.create_string_buffer(_SOCKADDR)
        size = ctypes.c_uint32(_SOCKADDR)
        if getsockname(fd, name, ctypes.byref(size)) != 0:
            return
        family = ctypes.c_ushort.from_buffer(name).value
        if family in _LOOPBACK and name.raw[2:4] == b"\0\0":  # port 0: not bound
            at, loopback = _LOOPBACK[family]
            ctypes.memmove(ctypes.addressof(name) + at, loopback, len(loopback))
            bind(fd, name, size.value)

    def on_bind(fd: int, address: int, length: int) -> int:
        copy = _rewritten(address, length)
        return bind(fd, address if copy is None else copy, length)

    def on_connect(fd: int, address: int, length: int) -> int:
        bound_on_loopback(fd)
        return connect(fd, address, length)

    def on_sendto(fd, buffer, size, flags, address, length) -> int:
        if address:
            bound_on_loopback(fd)
        return sendto(fd, buffer, size, flags, address, length)

    return {
        "bind": _BIND(on_bind),
        "connect": _CONNECT(on_connect),
        "sendto": _SENDTO(on_sendto),
    }


def _imports(library: ctypes.CDLL) -> dict[str, int]:
    """The addresses of the table entries through which ``library`` calls the functions it
    imports (its PLT relocations), by function name."""
    dlinfo = ctypes.CDLL(None).dlinfo
    link = ctypes.POINTER(_LinkMap)()
    if dlinfo(ctypes.c_void_p(library._handle), _RTLD_DI_LINKMAP, ctypes.byref(link)) != 0:
        raise _refuse("the dynamic loader does not describe liblsl")
    base = link.contents.l_addr
    dynamic, tags = link.contents.l_ld, {}
    while (tag := ctypes.c_int64.from_address(dynamic).value) != 0:
        tags[tag] = ctypes.c_uint64.from_address(dynamic + 8).value
        dynamic += 16
    if tags.get(_DT["pltrel"]) != _DT_RELA or not all(t in tags for t in _DT.values()):
        raise _refuse("liblsl's import table is not of the kind marse reads")

    def address(tag: int) -> int:  # glibc relocates these entries in place on most machines
        return tags[tag] if tags[tag] >= base else base + tags[tag]

    strtab, symtab, rela = (address(_DT[k]) for k in ("strtab", "symtab", "jmprel"))
    slots = {}
    for entry in range(rela, rela + tags[_DT["pltrelsz"]], _RELA):
        offset = ctypes.c_uint64.from_address(entry).value
        symbol = symtab + (ctypes.c_uint64.from_address(entry + 8).value >> 32) * _SYM
        name = ctypes.string_at(strtab + ctypes.c_uint32.from_address(symbol).value)
        slots[name.decode()] = base + offset
    return slots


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
    if not set(hooks) <= set(slots):
        raise _refuse("liblsl does not import the socket calls marse redirects")
    mprotect = ctypes.CDLL(None).mprotect
    mprotect.argtypes = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int)
    page = mmap.PAGESIZE
    for name, hook in hooks.items():
        slot = slots[name]
        if mprotect(slot - slot % page, page, _PROTECT_RW) != 0:
            raise _refuse("liblsl's import table cannot be written")
        ctypes.c_void_p.from_address(slot).value = ctypes.cast(hook, ctypes.c_void_p).value
    _held.extend(hooks.values())
