"""One version string and one code fingerprint."""

from __future__ import annotations

import sys

from sensors.provenance import UNKNOWN_VERSION, code_fingerprint, package_version


def test_package_version_is_a_version_string():
    v = package_version()
    assert v == UNKNOWN_VERSION or v[0].isdigit()


def test_fingerprint_follows_the_source(tmp_path, monkeypatch):
    pkg = tmp_path / "fp_pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    first = code_fingerprint("fp_pkg")
    assert len(first) == 64 and code_fingerprint("fp_pkg") == first
    assert code_fingerprint("fp_pkg.sub.a") != first          # one module vs the whole package
    (pkg / "sub" / "a.py").write_text("X = 2\n")
    code_fingerprint.cache_clear()
    assert code_fingerprint("fp_pkg") != first
    (pkg / "sub" / "a.py").write_text("X = 1\n")
    code_fingerprint.cache_clear()
    assert code_fingerprint("fp_pkg") == first
    sys.modules.pop("fp_pkg", None)


def test_sim_fingerprint_is_the_shared_one():
    from sim import source_fingerprint

    assert source_fingerprint() == code_fingerprint("sim")
