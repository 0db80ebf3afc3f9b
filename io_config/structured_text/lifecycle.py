"""``FB_init`` and ``FB_exit``: the methods TwinCAT calls when an instance is made and
before it is removed (Beckhoff Infosys, "FB_init, FB_reinit, FB_exit").

``METHOD FB_init : BOOL`` with ``VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL;``
(and further inputs, at their initial values here) runs once the instance's variables
have their initial values, before its first cycle, with ``bInitRetains := TRUE``
(retain variables are being initialised: a cold start) and ``bInCopyCode := FALSE``
(no online change); again at every cold start (``reset``). The instances a block
holds are made, and initialised, before it; in a block that EXTENDS another the base's
FB_init runs first, implicitly, then the block's own. A declaration ``x : FB_X(a, b);``
(or ``FB_X(iName := a)``) gives the further inputs of the chain's last FB_init; they are
evaluated when the holding instance is made and given again at every cold start.

``METHOD FB_exit : BOOL`` with ``VAR_INPUT bInCopyCode : BOOL;`` runs before the
instance's state is discarded, at a cold start (``reset``), with ``bInCopyCode :=
FALSE``: the block's own first, then its base's.
"""

from __future__ import annotations

from io_config.structured_text.symbols import Library, MethodSig
from io_config.structured_text.types import BOOL, FbType

#: The inputs each method must start with (upper case).
REQUIRED = {"FB_INIT": ("BINITRETAINS", "BINCOPYCODE"), "FB_EXIT": ("BINCOPYCODE",)}
_SPELLED = {"FB_INIT": "VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL; END_VAR",
            "FB_EXIT": "VAR_INPUT bInCopyCode : BOOL; END_VAR"}


def lifecycle_problem(sig: MethodSig) -> str:
    """Why a METHOD named FB_init or FB_exit does not have TwinCAT's signature ('' when
    it has, or is another method)."""
    key = sig.name.upper()
    if key not in REQUIRED:
        return ""
    need = REQUIRED[key]
    names = [n for n, _ in sig.inputs[:len(need)]]
    types_ok = all(str(t) == str(BOOL) for _, t in sig.inputs[:len(need)])
    others = [n for n, _ in sig.inputs[len(need):] if n not in sig.defaults]
    if tuple(names) != need or not types_ok or sig.inouts or others:
        return (f"METHOD {sig.name} must start with {_SPELLED[key]} (further inputs "
                "scalar, at their initial values; no VAR_IN_OUT)")
    return ""


def _chain(fb: FbType) -> list[FbType]:
    """``fb`` and the blocks it extends, the first base first."""
    chain: list[FbType] = []
    block: FbType | None = fb
    while block is not None:
        chain.append(block)
        block = block.base
    return chain[::-1]


def _own_methods(library: Library, fb: FbType, key: str) -> list[tuple[FbType, MethodSig]]:
    """The blocks of ``fb``'s chain, first base first, that declare the method ``key``."""
    out = []
    for block in _chain(fb):
        sig = library.methods.get(block.name.upper(), {}).get(key)
        if sig is not None and sig.owner == block.name.upper() and not sig.abstract:
            out.append((block, sig))
    return out


def init_arguments(library: Library, fb: FbType) -> MethodSig | None:
    """The FB_init that takes the arguments of a declaration ``x : FB_X(a, b);``: the
    last one of ``fb``'s chain (a block without its own has its base's); None when none
    has inputs past ``bInitRetains, bInCopyCode``."""
    own = _own_methods(library, fb, "FB_INIT")
    if not own or len(own[-1][1].inputs) <= len(REQUIRED["FB_INIT"]):
        return None
    return own[-1][1]


def _calls(library: Library, fb: FbType, key: str, flags: tuple[str, ...]) -> list[str]:
    out: list[str] = []
    own = _own_methods(library, fb, key)
    for k, (block, sig) in enumerate(own):
        extra = [sig.defaults[n] for n, _ in sig.inputs[len(flags):]]
        if extra and key == "FB_INIT" and k == len(own) - 1:
            # The declaration's arguments (``x : FB_X(a, b);``), kept for a cold start.
            extra = [f"*(self.__dict__.get('st_fb_init_args') or ({', '.join(extra)},))"]
        args = ", ".join(["self", "_rt_init_ctx()", *flags, *extra])
        out.append(f"{block.py_name}.{sig.attr}({args})")
    return out


def init_calls(library: Library, fb: FbType) -> list[str]:
    """The calls of the FB_init methods of ``fb`` and its bases, base first."""
    return _calls(library, fb, "FB_INIT", ("True", "False"))


def exit_calls(library: Library, fb: FbType) -> list[str]:
    """The calls of the FB_exit methods of ``fb`` and its bases, ``fb``'s first."""
    return _calls(library, fb, "FB_EXIT", ("False",))[::-1]
