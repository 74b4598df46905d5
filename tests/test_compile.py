"""The kernel table of ``arm_bringup.compile``: one entry per package with kernels, from which
the compile, the cache check and the pruning of stale caches all read; a kernel set compiled
by ``main`` is never pruned right after."""

from __future__ import annotations

import importlib
import textwrap
from pathlib import Path

import pytest

from arm_bringup import compile as kc

SRC = Path(__file__).resolve().parents[1] / "ros_ws" / "src"


def test_every_package_with_kernels_has_one_entry_upstream_first():
    with_kernels = sorted(p.parent.parent.name for p in SRC.glob("*/*/kernels/jit.py"))
    assert sorted(e.name for e in kc.KERNELS) == with_kernels
    seen: set[str] = set()
    for entry in kc.KERNELS:
        kernel_set = entry.load()
        assert kernel_set.name == entry.name
        assert callable(importlib.import_module(entry.warm_up).warm_up)
        assert {u.name for u in kc.upstream(entry)} <= seen, entry.name  # upstream first
        seen.add(entry.name)
    assert [e.name for e in kc.KERNELS][0] == "arm_model"
    assert [u.name for u in kc.upstream(kc.KernelPackage.of("arm_ik"))] == ["arm_model"]


def test_a_set_starts_after_the_sets_it_calls_or_on_an_idle_core():
    model, ik, dynamics, impedance = (kc._Task(e, "warm_up") for e in kc.KERNELS)
    assert kc._next([model, ik, dynamics, impedance], set()) is model
    # the model compiling, a core free: the IK starts rather than the core idling
    assert kc._next([ik, dynamics, impedance], set()) is ik
    assert kc._next([dynamics, impedance], {"arm_model"}) is dynamics
    # the model's warm-up in halves, each a task of its own
    assert kc.KERNELS[0].parts() == ["arm_model.warmup:warm_up_kinematics",
                                     "arm_model.warmup:warm_up_dynamics"]
    assert kc.KERNELS[1].parts() == ["arm_ik.warmup:warm_up"]


def _fake_package(root: Path, name: str, upstream: str | None = None) -> kc.KernelPackage:
    """A package with one tiny kernel, laid out like ours: ``name/kernels/jit.py`` with its
    KernelSet (calling ``upstream``'s if given) and ``name/warmup.py``."""
    kernels = root / name / "kernels"
    kernels.mkdir(parents=True)
    (root / name / "__init__.py").write_text("")
    (kernels / "__init__.py").write_text("")
    up_import = (f"from {upstream}.kernels.jit import kernel as up_kernels\n" if upstream
                 else "")
    (kernels / "jit.py").write_text(textwrap.dedent(f"""\
        from pathlib import Path
        from arm_model.kernels.jit import KernelSet
        {up_import}
        kernel = KernelSet("{name}", Path(__file__).parent,
                           upstream={"(up_kernels,)" if upstream else "()"})
        """))
    call = f"from {upstream}.kernels.ops import twice as up\n" if upstream else ""
    (kernels / "ops.py").write_text(call + textwrap.dedent(f"""\
        from .jit import kernel

        @kernel
        def twice(x):
            return 2.0 * {"up(x)" if upstream else "x"}
        """))
    (root / name / "warmup.py").write_text(textwrap.dedent("""\
        def warm_up():
            for part in PARTS:
                part()

        def warm_float():
            from .kernels.ops import twice
            twice(1.5)

        def warm_int():
            from .kernels.ops import twice
            twice(3)

        PARTS = (warm_float, warm_int)
        """))
    return kc.KernelPackage.of(name)


@pytest.fixture
def fake_table(tmp_path, monkeypatch):
    """Two fake kernel packages (the second calling the first) with their cache in tmp_path,
    and a stale cache folder beside them."""
    monkeypatch.setenv("ARM_KERNEL_CACHE", str(tmp_path / "cache"))
    monkeypatch.syspath_prepend(str(tmp_path / "src"))
    token = tmp_path.name.replace("-", "_")  # unique module names: sys.modules is shared
    base = _fake_package(tmp_path / "src", f"fake_base_{token}")
    down = _fake_package(tmp_path / "src", f"fake_down_{token}", upstream=base.name)
    stale = tmp_path / "cache" / f"{base.name}-0000000000000000"
    stale.mkdir(parents=True)
    return (base, down), stale


def test_a_compiled_kernel_set_is_kept_and_a_stale_one_removed(fake_table, capsys):
    table, stale = fake_table
    assert kc.missing(table) == [e.name for e in table]
    assert kc.main(table, workers=1) == 0  # the base first, then the set that calls it
    for entry in table:
        cache = entry.load().cache_dir
        # compiled by its warm-up, and still there after the prune that followed
        assert cache.is_dir() and any(cache.rglob("*.nbi")), entry.name
    assert not stale.exists()
    assert kc.missing(table) == []
    out = capsys.readouterr().out
    assert "removed 1 stale" in out
    assert f"{table[0].name}:warm_float" in out and f"{table[0].name}:warm_int" in out
    assert "check" in out


def test_a_set_missing_from_the_table_is_what_the_prune_removes(fake_table):
    """The failure the single table prevents: a kernel set compiled by a warm-up but not in
    the list the prune keeps loses its cache at once."""
    (base, down), _ = fake_table
    assert kc.main((base, down), workers=2) == 0  # both at once
    removed = kc._prune((base,))
    assert removed == [down.load().cache_dir.name]
    assert kc.missing((base, down)) == [down.name]


def test_a_failing_warm_up_exits_1_naming_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ARM_KERNEL_CACHE", str(tmp_path / "cache"))
    monkeypatch.syspath_prepend(str(tmp_path / "src"))
    name = f"fake_broken_{tmp_path.name.replace('-', '_')}"
    entry = _fake_package(tmp_path / "src", name)
    (tmp_path / "src" / name / "warmup.py").write_text(
        "def warm_up():\n    raise ValueError('no')\n")
    assert kc.main((entry,)) == 1
    assert f"kernel compile failed: {name}: ValueError: no" in capsys.readouterr().err
