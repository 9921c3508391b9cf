"""FMUs unpacked once per content (ehst.cosim.unpacked): entry made once, refused archives
leave nothing, an unwritable cache falls back to the caller's folder, unused entries expire."""

from __future__ import annotations

import os
import time
import zipfile

import pytest

import ehst.cosim.unpacked as unpacked
from ehst.archive import ArchiveError
from ehst.files import file_sha256


def _archive(path, members: dict) -> str:
    with zipfile.ZipFile(path, "w") as archive:
        for name, text in members.items():
            archive.writestr(name, text)
    return str(path)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    root = tmp_path / "unpacked"
    monkeypatch.setenv("EHST_UNPACKED_CACHE", str(root))
    return root


def test_an_archive_is_unpacked_once_under_its_content_digest(tmp_path, cache, monkeypatch):
    fmu = _archive(tmp_path / "a.fmu", {"modelDescription.xml": "<x/>", "resources/r.txt": "r"})
    folder = unpacked.unpacked_fmu(fmu, tmp_path / "fallback")
    assert folder == str(cache / file_sha256(fmu))
    assert (cache / file_sha256(fmu) / "resources" / "r.txt").read_text() == "r"

    def refuse(*args):
        raise AssertionError("unpacked a second time")

    monkeypatch.setattr(unpacked, "safe_extract", refuse)
    assert unpacked.unpacked_fmu(fmu, tmp_path / "fallback") == folder  # the entry, as is
    copy = tmp_path / "copy.fmu"  # the same bytes elsewhere: the same entry
    copy.write_bytes(open(fmu, "rb").read())
    assert unpacked.unpacked_fmu(copy, tmp_path / "fallback") == folder
    other = _archive(tmp_path / "c.fmu", {"modelDescription.xml": "<y/>"})
    with pytest.raises(AssertionError):  # other content: a new entry is needed
        unpacked.unpacked_fmu(other, tmp_path / "fallback")
    assert not (tmp_path / "fallback").exists()


def test_a_refused_archive_leaves_no_entry_and_no_staging_folder(tmp_path, cache):
    bad = _archive(tmp_path / "bad.fmu", {"../outside.txt": "x"})
    with pytest.raises(ArchiveError, match="outside.txt"):
        unpacked.unpacked_fmu(bad, tmp_path / "fallback")
    assert list(cache.iterdir()) == []
    assert not (tmp_path / "outside.txt").exists()


def test_an_unwritable_cache_unpacks_into_the_fallback_folder(tmp_path, monkeypatch):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file where the cache folder would be")
    monkeypatch.setenv("EHST_UNPACKED_CACHE", str(blocker / "unpacked"))
    fmu = _archive(tmp_path / "a.fmu", {"modelDescription.xml": "<x/>"})
    folder = unpacked.unpacked_fmu(fmu, tmp_path / "fallback")
    assert folder == str(tmp_path / "fallback")
    assert (tmp_path / "fallback" / "modelDescription.xml").read_text() == "<x/>"


def test_entries_unused_for_the_keep_time_are_removed_when_one_is_made(tmp_path, cache):
    old = _archive(tmp_path / "old.fmu", {"modelDescription.xml": "<old/>"})
    recent = _archive(tmp_path / "recent.fmu", {"modelDescription.xml": "<recent/>"})
    old_entry = unpacked.unpacked_fmu(old, tmp_path / "f1")
    recent_entry = unpacked.unpacked_fmu(recent, tmp_path / "f2")
    stale = time.time() - (unpacked.KEEP_DAYS + 1) * 86400.0
    os.utime(old_entry, (stale, stale))
    almost = time.time() - (unpacked.KEEP_DAYS - 1) * 86400.0
    os.utime(recent_entry, (almost, almost))
    unpacked.unpacked_fmu(_archive(tmp_path / "new.fmu", {"modelDescription.xml": "<n/>"}),
                          tmp_path / "f3")
    assert not os.path.exists(old_entry)
    assert os.path.isdir(recent_entry)
    unpacked.unpacked_fmu(recent, tmp_path / "f2")  # a use touches the entry
    assert os.stat(recent_entry).st_mtime > almost + 86400.0
