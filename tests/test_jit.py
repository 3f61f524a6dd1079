"""numba's cache files are rebuilt when any source of the package changes."""

from coopenv.jit import purge_stale_caches


def test_stale_caches_are_purged_when_a_source_changes(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub" / "__pycache__").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    stamp = pkg / "__pycache__" / "kernels.fingerprint"
    cache = pkg / "sub" / "__pycache__" / "b.f-1.py311.nbi"

    assert purge_stale_caches(pkg, stamp)  # first run: no fingerprint yet
    cache.write_text("machine code")
    assert not purge_stale_caches(pkg, stamp) and cache.exists()  # nothing changed: kept
    (pkg / "a.py").write_text("x = 3\n")  # another module's source changed
    assert purge_stale_caches(pkg, stamp) and not cache.exists()


def test_an_entry_point_is_compiled_for_the_arguments_types_without_running_the_kernel():
    import numba
    import numpy as np

    from coopenv.jit import entry_point

    @numba.njit
    def bump(a):
        a[0] += 1.0
        return a[0]

    a = np.zeros(1)
    call = entry_point(bump, a)
    assert a[0] == 0.0  # the binding ran nothing (a kernel that writes its arguments is bound mid-episode)
    assert call(a) == 1.0 and a[0] == 1.0
    entry_point(bump, a)  # bound again, already compiled
    assert a[0] == 1.0
