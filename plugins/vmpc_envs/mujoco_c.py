"""MuJoCo's C functions, callable from numba-compiled code, and raw pointers into MjModel / MjData.

The `mujoco` package's bindings cost about a microsecond of Python per call; a loop over physics substeps
and candidates that calls `mj_step1`, `mj_jacSite`, `mj_fullM` and `mj_step2` for each pays that many times
per substep. Here the same functions of the same library (the `libmujoco` the bindings load) are declared
as external symbols, so a jitted loop calls them directly; results are the bindings' bit for bit (they run
the same code). Pointers are passed as addresses (`MjModel._address`, `MjData._address`, an array's
`ctypes.data`) and turned into pointers inside the jitted code, so the compiled functions cache on disk.

These calls bypass the bindings' error handling: where the bindings would raise `mujoco.FatalError` (MuJoCo's
stack overflowing in a state with very many contacts, say), MuJoCo prints its message and the process ends.
In `vmpc_envs` that is a roll-out worker, or a process whose env.step would have failed in the same state.

numba's on-disk cache of a jitted function is checked against that function's own file only: after changing
a declaration here, clear the `__pycache__` of the modules that call it (vmpc_envs/osc.py).
"""

from __future__ import annotations

import os

import mujoco
from llvmlite import binding
from numba import types
from numba.extending import intrinsic


def _library() -> str:
    folder = os.path.dirname(mujoco.__file__)
    names = sorted(name for name in os.listdir(folder)
                   if name.startswith("libmujoco.so")  # Linux; then macOS and Windows
                   or name.startswith("libmujoco") and name.endswith(".dylib") or name == "mujoco.dll")
    if not names:
        raise ImportError(f"no libmujoco shared library next to the mujoco bindings in {folder}")
    return os.path.join(folder, names[-1])


binding.load_library_permanently(_library())  # the symbols below resolve against it

_doubles = types.CPointer(types.float64)
step1 = types.ExternalFunction("mj_step1", types.void(types.voidptr, types.voidptr))
step2 = types.ExternalFunction("mj_step2", types.void(types.voidptr, types.voidptr))
jac_site = types.ExternalFunction("mj_jacSite", types.void(types.voidptr, types.voidptr, _doubles, _doubles,
                                                           types.int32))
full_m = types.ExternalFunction("mj_fullM", types.void(types.voidptr, _doubles, _doubles))


@intrinsic
def pointer(typingctx, address):
    """An address (uintp) as `void*`, for the model and data arguments."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.voidptr))
    return types.voidptr(types.uintp), codegen


@intrinsic
def doubles(typingctx, address):
    """An address (uintp) as `double*`: for `numba.carray` views and MuJoCo's `mjtNum*` arguments."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(_doubles))
    return _doubles(types.uintp), codegen
