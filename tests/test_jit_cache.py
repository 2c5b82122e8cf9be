"""JIT compilation and its on-disk cache (``solvers.jit``), and the size rule that chooses
expansion and JIT (``solvers.strategy``).

Compiled results are checked against CasADi's own virtual machine (an independent evaluator of
the same expression); cache behaviour across processes is checked by running fresh Python
processes and reading their compile / load counts. Every test uses a private cache folder
(``OCP_CACHE_DIR``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from solvers import jit, strategy
from solvers.nlp import NLPSolver

ROOT = Path(__file__).resolve().parents[1]
needs_cc = pytest.mark.skipif(jit.find_compiler() is None, reason="no C compiler")

# one script, run in fresh processes: a compiled Function and a JIT-compiled NLP
SCRIPT = """
import json, casadi as ca, numpy as np
from solvers import jit
from solvers.nlp import NLPSolver
x = ca.SX.sym("x", 3)
fn = ca.Function("cache_probe", [x],
                 [ca.vertcat(ca.sin(x[0]) * x[1], ca.exp(x[2]) / (1 + x[0] ** 2))])
value = np.array(jit.compile_function(fn, ("-O1",))(np.array([0.3, -1.2, 0.7]))).ravel()
w = ca.MX.sym("w", 2)
nlp = NLPSolver({"x": w, "f": (1 - w[0]) ** 2 + 100 * (w[1] - w[0] ** 2) ** 2}, jit=True,
                jit_flags=("-O1",))
res = nlp.solve([-1.2, 1.0])
print(json.dumps({"stats": jit.STATS, "value": value.tolist(), "x": res.x.tolist()}))
"""


def run_script(cache: Path) -> tuple[dict, str]:
    env = {**os.environ, "OCP_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         env=env, check=True, cwd=str(cache.parent))
    return json.loads(out.stdout.strip().splitlines()[-1]), out.stderr


@needs_cc
def test_second_process_loads_from_the_cache_and_a_corrupt_entry_is_rebuilt(tmp_path):
    cache = tmp_path / "cache"
    first, _ = run_script(cache)
    assert first["stats"] == {"compiled": 2, "loaded": 0}
    second, _ = run_script(cache)
    assert second["stats"] == {"compiled": 0, "loaded": 2}   # no compiler call
    assert second["value"] == first["value"] and second["x"] == first["x"]
    # corrupt every cached library: the next process warns and compiles again, no crash
    libs = sorted((cache / "jit").rglob("*.so")) or sorted((cache / "jit").rglob("*.dylib"))
    assert len(libs) == 2
    for lib in libs:
        lib.write_bytes(b"not a shared library")
    third, err = run_script(cache)
    assert third["stats"] == {"compiled": 2, "loaded": 0}
    assert err.count("JITCacheWarning") == 2
    assert third["value"] == first["value"] and third["x"] == first["x"]
    # the VM gives the same numbers: Rosenbrock's optimum (1, 1) to IPOPT's tolerance 1e-8
    assert np.allclose(first["x"], [1.0, 1.0], atol=1e-7)
    x0 = np.array([0.3, -1.2, 0.7])
    vm = [np.sin(x0[0]) * x0[1], np.exp(x0[2]) / (1 + x0[0] ** 2)]
    assert np.allclose(first["value"], vm, rtol=1e-12, atol=0)   # a few ulps


@needs_cc
def test_compiled_function_equals_the_vm(tmp_path, monkeypatch):
    from models.robots import puma560

    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    fd = puma560().functions["forward_dynamics"]
    fast = jit.compile_function(fd, ("-O1",))
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd, tau = rng.uniform(-1, 1, (3, 6))
        vm = np.array(fd(q, qd, tau)).ravel()
        compiled = np.array(fast(q, qd, tau)).ravel()
        # the same operations in the same order (no -ffast-math: the compiler does not
        # reassociate), so agreement is to the rounding of a ~1000-operation graph
        assert np.allclose(compiled, vm, rtol=1e-12, atol=1e-12 * np.max(np.abs(vm)))


@needs_cc
def test_jit_nlp_equals_the_vm(tmp_path, monkeypatch):
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    w = ca.MX.sym("w", 3)
    prob = {"x": w, "f": ca.sumsqr(w - ca.DM([1, 2, 3])) + w[0] * w[1],
            "g": ca.vertcat(w[0] + w[1] + w[2], w[0] * w[2])}
    kw = {"lbg": [1.0, -np.inf], "ubg": [1.0, 0.5]}
    vm = NLPSolver(prob, jit=False, **kw).solve(np.zeros(3))
    compiled = NLPSolver(prob, jit=True, jit_flags=("-O1",), **kw)
    assert compiled.jit
    res = compiled.solve(np.zeros(3))
    # the same IPOPT iterations on the same function values (to rounding)
    assert res.iterations == vm.iterations
    assert np.allclose(res.x, vm.x, rtol=0, atol=1e-12)


def test_cache_folder_follows_the_platform(monkeypatch, tmp_path):
    monkeypatch.delenv("OCP_CACHE_DIR", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert jit.cache_dir() == tmp_path / "xdg" / "ocp-toolbox"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert jit.cache_dir() == Path.home() / ".cache" / "ocp-toolbox"
    monkeypatch.setattr(sys, "platform", "darwin")
    assert jit.cache_dir() == Path.home() / "Library" / "Caches" / "ocp-toolbox"
    monkeypatch.setattr(sys, "platform", "win32")
    monkeypatch.setenv("LOCALAPPDATA", str(tmp_path / "local"))
    assert jit.cache_dir() == tmp_path / "local" / "ocp-toolbox" / "Cache"
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path / "mine"))
    assert jit.cache_dir() == tmp_path / "mine"


@needs_cc
def test_clear_cache_and_the_cli(tmp_path, monkeypatch, capsys):
    from ocp.cli import main

    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    src = "double cache_clear_probe(double x) { return 2 * x; }\n"
    lib = jit.compile_library(src, "probe")
    assert Path(lib).is_file()
    assert jit.compile_library(src, "probe") == lib       # cached: same entry
    assert jit.clear_cache() == 1
    assert not Path(lib).exists() and jit.clear_cache() == 0
    jit.compile_library(src, "probe")
    assert main(["cache", "clear"]) == 0
    assert "removed 1 compiled" in capsys.readouterr().out
    assert not Path(lib).exists()


def test_cache_key_changes_with_source_flags_and_casadi(monkeypatch):
    monkeypatch.setattr(jit, "_compiler_identity", lambda cc: "cc 1.0")
    base = jit.cache_key("int f;", ("-O1",), "cc")
    assert base == jit.cache_key("int f;", ("-O1",), "cc")
    assert base != jit.cache_key("int g;", ("-O1",), "cc")
    assert base != jit.cache_key("int f;", ("-O2",), "cc")
    monkeypatch.setattr(ca, "__version__", "0.0.0")
    assert base != jit.cache_key("int f;", ("-O1",), "cc")


def test_no_compiler_means_the_vm_with_one_notice(monkeypatch):
    monkeypatch.setattr(jit, "_COMPILER", [None])
    monkeypatch.setattr(jit, "_NOTICE_GIVEN", [False])
    monkeypatch.delenv("OCP_JIT", raising=False)
    with pytest.warns(jit.JITUnavailableWarning, match="no C compiler"):
        assert not jit.jit_available()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not jit.jit_available()                    # once per process
        s = big_mapped_nlp(n=2000)
        assert s.strategy.size > strategy.EXPAND_LIMIT and not s.jit and not s.expanded


def big_mapped_nlp(n: int, **options) -> NLPSolver:
    """A chain of n identical nonlinear stages as one SX stage Function mapped over n."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    terms = x
    for _ in range(30):
        terms = ca.sin(terms) + y * terms
    stage = ca.Function("stage", [x, y], [terms])
    w = ca.MX.sym("w", 2, n)
    r = stage.map(n)(w[0, :], w[1, :])
    return NLPSolver({"x": ca.vec(w), "f": ca.sumsqr(r) + ca.sumsqr(w)}, **options)


def test_size_estimate_counts_a_mapped_stage_n_times():
    s = big_mapped_nlp(n=50, expand=True, jit=False)
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    per_stage = 0
    terms = x
    for _ in range(30):
        terms = ca.sin(terms) + y * terms
    per_stage = ca.Function("s", [x, y], [terms]).n_instructions()
    w, fg = s._fg.mx_in(0), s._fg
    expanded = fg.expand().n_instructions()
    # the estimate: 50 stages plus the MX operations around them; the expanded graph has the
    # same 50 stages (its inputs and outputs counted per element instead of per matrix)
    assert 50 * per_stage <= s.strategy.size <= 50 * per_stage + 50
    assert abs(expanded - s.strategy.size) <= 0.1 * expanded
    assert w.numel() == 100


def test_large_problems_stay_mx_small_ones_expand(monkeypatch):
    monkeypatch.setenv("OCP_JIT", "0")
    small = big_mapped_nlp(n=20)
    assert small.expanded and not small.jit
    large = big_mapped_nlp(n=2000)
    assert not large.expanded and not large.jit
    assert "OCP_JIT=0" in large.strategy.reason
    # both reach the stationary point the VM finds with everything expanded
    ref = big_mapped_nlp(n=2000, expand=True, jit=False).solve(np.full(4000, 0.1))
    res = large.solve(np.full(4000, 0.1))
    assert np.allclose(res.x, ref.x, atol=1e-9)   # same iterations, to rounding


@needs_cc
def test_long_horizons_jit_automatically(monkeypatch):
    monkeypatch.delenv("OCP_JIT", raising=False)
    s = big_mapped_nlp(n=2000)
    assert s.jit and not s.expanded
    assert s.strategy.size >= strategy.JIT_MIN_REPEAT * s.strategy.distinct
    ref = big_mapped_nlp(n=2000, expand=True, jit=False).solve(np.full(4000, 0.1))
    assert np.allclose(s.solve(np.full(4000, 0.1)).x, ref.x, atol=1e-9)


@pytest.mark.skipif(sys.platform == "win32", reason="the fake compiler is a shell script")
def test_compiler_version_is_asked_once_per_binary(tmp_path, monkeypatch):
    """The ``--version`` line enters every cache key; it is remembered on disk per binary
    (path, size, mtime), so a fresh process does not run the compiler to load a library,
    and a changed binary (an upgrade) is asked again."""
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path / "cache"))
    calls = tmp_path / "calls.txt"
    fake = tmp_path / "fakecc"
    fake.write_text(f"#!/bin/sh\necho x >> {calls}\necho 'fakecc 1.0 (test)'\n")
    fake.chmod(0o755)
    assert jit._version_line(str(fake)) == "fakecc 1.0 (test)"
    assert jit._version_line(str(fake)) == "fakecc 1.0 (test)"     # from the memo
    assert calls.read_text().count("x") == 1
    fake.write_text(f"#!/bin/sh\necho x >> {calls}\necho 'fakecc 2.0 (test)'\n")
    os.utime(fake, ns=(1, 2_000_000_000))                           # a different binary
    assert jit._version_line(str(fake)) == "fakecc 2.0 (test)"
    assert calls.read_text().count("x") == 2
    jit.clear_cache()
    assert not (tmp_path / "cache" / "compilers").exists()
