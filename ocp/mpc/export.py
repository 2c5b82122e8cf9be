"""``export_c``: an ``MPC`` (``"rti"`` / ``"sqp"``) as a standalone C library for embedded use.

    mpc = MPC(ocp, scheme="rti", qp_solver="qrqp", qp_fallback=None, reference="x_ref")
    folder = export_c(mpc, "build/cartpole_mpc", name="cartpole")   # or mpc.export_c(...)
    # cc -O2 my_main.c build/cartpole_mpc/cartpole.c build/cartpole_mpc/cartpole_casadi.c -lm

The folder holds ``<name>.h`` (the documented C API and the sizes), ``<name>.c`` (the step:
plan, warm start, iteration control, fallback; static memory, no allocation),
``<name>_casadi.c/.h`` (CasADi-generated code of the Functions of
``ocp.mpc.export_functions``: the engine's own QP-building Function and its QP solver, which
must generate code: ``CODEGEN_QP_SOLVERS``; with ``qp_solver="riccati"`` also
``<name>_riccati.c``, the toolbox's structured QP solver in C), ``<name>_data.c`` (model and
problem parameters, control bounds, the default reference, as arrays), a ``Makefile`` and a
``CMakeLists.txt``.
The C step is ``MPC.step`` for the same scheme: the same QP data, the same QP solver with the
same options, the same acceptance test (``solvers.qp.ConicQP``'s KKT residuals; for
``"riccati"`` the interior point's own convergence test, as ``RiccatiConic``), the same
warm start (plan and multipliers shifted) and the same fallback (the shifted previous plan);
only the QP fallback solver is not exported (build the MPC with ``qp_fallback=None`` for an
identical computation). Weights and bounds inside the OCP's expressions are compiled in;
what the OCP declares as parameters (``ocp.parameter``) stays adjustable through the arrays.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from models.tableaus import EXPLICIT_TABLEAUS
from ocp.errors import InvalidInputError, SolverError, UnknownNameError
from ocp.mpc.export_functions import (
    iteration_function,
    parameters_function,
    plant_function,
    shift_function,
)
from ocp.mpc.export_templates import C_SOURCE, CMAKE, HEADER, MAKEFILE
from solvers.checks import integer, path_value
from solvers.names import casadi_identifier
from solvers.riccati_c import conic_function

CODEGEN_QP_SOLVERS = ("qrqp", "riccati")
"""QP solvers whose C is self-contained: qrqp of ``casadi.conic`` (CasADi 3.8.2, checked:
qrqp's generated code compiles alone; the code generated for OSQP, DAQP and HiGHS includes
their own headers (``osqp/osqp.h``, ``daqp/api.h``, ``interfaces/highs_c_api.h``) and needs
their C libraries, which the CasADi wheel does not ship; qpOASES' is an ``#error``), and the
toolbox's structured ``"riccati"`` solver (``solvers.riccati_c``: its C source is written
into the folder as ``<name>_riccati.c``, called by the generated code)."""
OPTIONS = ("plant_integrator", "plant_substeps")
"""The keyword options of ``export_c`` (and ``MPC.export_c``)."""
PLANT_INTEGRATORS = (*sorted(EXPLICIT_TABLEAUS), "semi_implicit_euler")
"""Plant integrators whose step CasADi generates as plain C (an implicit tableau's Newton
solver and CVODES cannot be code-generated)."""
MAX_NAME = 200
"""The longest C name prefix: file names ``<name>_riccati.c`` stay within 255 bytes."""


def export_c(mpc: Any, folder: str | Path, name: str = "mpc", *, plant_integrator: str = "rk4",
             plant_substeps: int = 10) -> Path:
    """Write ``mpc`` as a standalone C library into ``folder`` (created); returns the folder.

    Args:
        mpc: an ``ocp.MPC`` with scheme ``"rti"`` or ``"sqp"`` and a QP solver in
            ``CODEGEN_QP_SOLVERS``.
        folder: the output folder (files of the same names are overwritten).
        name: prefix of the C names and files (made a C identifier).
        plant_integrator, plant_substeps: the model over one period dt for ``<name>_simulate``
            (a plant for closed-loop tests in C: ``Model.discretize(dt, integrator, substeps)``).
    """
    engine: Any = getattr(mpc, "engine", None)
    if getattr(mpc, "scheme", None) not in ("rti", "sqp") or not hasattr(engine, "qp"):
        raise InvalidInputError(f"export_c: expected an MPC with scheme 'rti' or 'sqp', got "
                                f"scheme {getattr(mpc, 'scheme', None)!r}")
    if engine.conic.solver not in CODEGEN_QP_SOLVERS:
        raise InvalidInputError(f"export_c: the QP solver must generate C code: expected one of "
                                f"{list(CODEGEN_QP_SOLVERS)}, got {engine.conic.solver!r} "
                                f"(build the MPC with qp_solver='qrqp' or 'riccati')")
    cname = _c_name(name)
    if plant_integrator not in PLANT_INTEGRATORS:
        raise UnknownNameError(f"plant_integrator: expected one of {list(PLANT_INTEGRATORS)} "
                               f"(generated as plain C), got {plant_integrator!r}")
    plant_substeps = integer(plant_substeps, "plant_substeps")
    out = _folder(folder)
    st = mpc.st
    qp_function = None
    if engine.conic.solver == "riccati":
        qp_name = f"{cname}_riccati"
        source = engine.conic.structured.conic_source(qp_name)
        _write(out / f"{qp_name}.c", source)
        qp_function = conic_function(qp_name, source)
    functions = [iteration_function(engine, f"{cname}_iteration", qp_function),
                 shift_function(engine, f"{cname}_shift"),
                 parameters_function(st, f"{cname}_parameters_matrix"),
                 plant_function(mpc.model, st.dt, plant_integrator, plant_substeps,
                                f"{cname}_plant")]
    _generate(functions, out, f"{cname}_casadi")
    sizes = _sizes(mpc, engine, functions, cname)
    _write(out / f"{cname}.h", _fill(HEADER, cname, sizes))
    _write(out / f"{cname}.c", _fill(C_SOURCE, cname, sizes))
    _write(out / f"{cname}_data.c", _data(mpc, cname))
    _write(out / "Makefile", _fill(MAKEFILE, cname, sizes))
    _write(out / "CMakeLists.txt", _fill(CMAKE, cname, sizes))
    return out


def _c_name(name: Any) -> str:
    """The C name prefix made from ``name`` (a non-empty str), or a toolbox error."""
    if not isinstance(name, str) or not name.strip():
        raise InvalidInputError(f"name: expected a non-empty string (the C name prefix), got "
                                f"{name!r}")
    cname = casadi_identifier(name)
    if len(cname) > MAX_NAME:
        raise InvalidInputError(f"name: expected at most {MAX_NAME} characters, got "
                                f"{len(cname)}")
    return cname


def _folder(folder: Any) -> Path:
    """``folder`` (a str or os.PathLike path, created if missing) as a Path, or a toolbox
    error naming it: not a path, empty, a NUL byte, an existing file, or not creatable."""
    out = path_value(folder, "folder", "a non-empty folder path (str or os.PathLike)")
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"folder: expected a folder, got the existing file {str(out)!r}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidInputError(f"folder: cannot create {str(out)!r} ({exc.strerror})") from None
    return out


def _write(target: Path, text: str) -> None:
    """``text`` into ``target``, or a toolbox error naming the file (not writable)."""
    try:
        target.write_text(text)
    except OSError as exc:
        raise InvalidInputError(f"folder: cannot write {str(target)!r} ({exc.strerror})") from None


def export_with_options(mpc: Any, folder: Any, name: Any, options: Mapping[str, Any]) -> Path:
    """``export_c(mpc, folder, name, **options)`` with the option names checked first
    (``MPC.export_c``): an unknown one is a toolbox error listing ``OPTIONS``."""
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise UnknownNameError(f"export_c: unknown options {unknown}; expected some of "
                               f"{list(OPTIONS)}")
    return export_c(mpc, folder, name, **options)


def _generate(functions: list[ca.Function], out: Path, base: str) -> None:
    """CasADi's C code of ``functions`` in ``<base>.c`` and ``<base>.h``."""
    gen = ca.CodeGenerator(f"{base}.c", {"with_header": True})
    for fn in functions:
        gen.add(fn)
    try:
        gen.generate(str(out) + "/")
    except RuntimeError as exc:
        raise SolverError(f"export_c: CasADi could not generate C code: {exc}",
                          status="codegen failed") from exc


def _sizes(mpc: Any, engine: Any, functions: list[ca.Function],
           cname: str) -> dict[str, Any]:
    """The numbers (and file names) the C templates are filled with."""
    st = mpc.st
    work = [max(int(getattr(f, s)()) for f in functions)
            for s in ("sz_arg", "sz_res", "sz_iw", "sz_w")]
    return {"NX": st.nx, "NXA": st.nxa, "NU": st.nu, "N": st.N, "NR": st.n_r,
            "NPM": st.n_p, "NUSER": st.n_user, "NPP": st.nP,
            "NZ": int(engine.conic.args["g"].size), "NA": int(engine.conic.args["lba"].size),
            "DT": repr(float(st.dt)), "SCHEME_SQP": int(mpc.scheme == "sqp"),
            "MAX_ITER": int(engine.max_iter), "TOL": repr(float(engine.tol)),
            "FIRST_ITER": int(mpc.first_step_iterations), "WARM": int(mpc.warm_start),
            "SZ_ARG": work[0], "SZ_RES": work[1], "SZ_IW": max(work[2], 1),
            "SZ_W": max(work[3], 1), "QP": engine.conic.solver,
            "QP_OBJ": f" {cname}_riccati.o" if engine.conic.solver == "riccati" else "",
            "QP_SRC": f" {cname}_riccati.c" if engine.conic.solver == "riccati" else ""}


def _fill(template: str, cname: str, sizes: dict[str, Any]) -> str:
    """``template`` with ``@NAME@`` -> cname, ``@NAMEU@`` -> its upper case, ``@KEY@`` -> sizes."""
    text = template.replace("@NAME@", cname).replace("@NAMEU@", cname.upper())
    for key, value in sizes.items():
        text = text.replace(f"@{key}@", str(value))
    return text


def _c_array(values: np.ndarray) -> str:
    """A C initialiser of doubles (INFINITY for infinite bounds; one 0 for an empty array)."""
    vals = np.asarray(values, dtype=float).ravel()
    if vals.size == 0:
        return "{0}"

    def item(v: float) -> str:
        if math.isinf(v):
            return "INFINITY" if v > 0 else "-INFINITY"
        return repr(float(v))
    return "{" + ", ".join(item(v) for v in vals) + "}"


def _data(mpc: Any, cname: str) -> str:
    """``<name>_data.c``: the parameters, bounds and default reference as arrays."""
    st = mpc.st
    p = np.asarray(mpc.problem.p_value, dtype=float)
    ref = np.tile(np.asarray(st.r_default, dtype=float), st.N + 1)
    return "\n".join([
        f"/* Data of the exported MPC {cname} (ocp.mpc.export): edit the parameters at run",
        "   time through these arrays; the bounds clip the returned control. */",
        "#include <math.h>", f'#include "{cname}.h"', "",
        f"double {cname}_model_parameters[{max(p.size, 1)}] = {_c_array(p)};",
        f"double {cname}_problem_parameters[{max(st.n_user, 1)}] = "
        f"{_c_array(st.user_default)};",
        f"const double {cname}_u_lb[{st.nu}] = {_c_array(st.ua_lb[:st.nu])};",
        f"const double {cname}_u_ub[{st.nu}] = {_c_array(st.ua_ub[:st.nu])};",
        f"const double {cname}_reference_default[{max(ref.size, 1)}] = {_c_array(ref)};", ""])
