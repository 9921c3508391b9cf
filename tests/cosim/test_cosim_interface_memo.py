"""FmuInterface.read remembers what it read by the file's bytes: the same bytes are parsed
once per process, other bytes at the same path (a rebuilt FMU) are read again."""

from __future__ import annotations

import shutil

import ehst.cosim.interface as interface_module
from ehst.cosim import FmuInterface


def test_the_same_bytes_are_parsed_once_and_new_bytes_again(test_fmus, tmp_path, monkeypatch):
    parsed = []
    real = interface_module.read_model_description

    def counting(path, **kwargs):
        parsed.append(path)
        return real(path, **kwargs)

    monkeypatch.setattr(interface_module, "read_model_description", counting)
    monkeypatch.setattr(interface_module, "_READ", {})
    names = sorted(test_fmus)
    first, second = tmp_path / "a.fmu", tmp_path / "b.fmu"
    shutil.copyfile(test_fmus[names[0]], first)
    shutil.copyfile(test_fmus[names[0]], second)  # the same bytes at another path
    a = FmuInterface.read(first)
    b = FmuInterface.read(second)
    assert len(parsed) == 1
    assert b.path == second and a.path == first  # each keeps the path it was read from
    assert (b.guid, b.model_name, b.ports.keys()) == (a.guid, a.model_name, a.ports.keys())
    shutil.copyfile(test_fmus[names[1]], first)  # another FMU written over the first path
    c = FmuInterface.read(first)
    assert len(parsed) == 2 and c.model_name != a.model_name
