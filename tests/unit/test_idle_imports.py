"""A campaign's analysis imports start once a worker is idle (``demo_campaign.IdleImports``)."""

from __future__ import annotations

import threading

from hopper_sim.launch import demo_campaign


def test_the_imports_start_when_fewer_trials_are_left_than_workers(monkeypatch):
    ran = threading.Event()
    monkeypatch.setattr(demo_campaign, "_import_analysis", ran.set)
    imports = demo_campaign.IdleImports(trials=8, workers=2)
    for _ in range(6):  # two trials left: both workers busy
        imports.one_done()
        assert imports.thread.ident is None and not ran.is_set()
    imports.one_done()  # one left: a worker is idle
    imports.join()
    assert ran.is_set()


def test_the_imports_start_at_once_with_a_worker_idle_from_the_start(monkeypatch):
    monkeypatch.setattr(demo_campaign, "_import_analysis", lambda: None)
    assert demo_campaign.IdleImports(trials=1, workers=2).thread.ident is not None


def test_the_imports_are_done_after_the_trials_if_no_worker_was_idle(monkeypatch):
    ran = threading.Event()
    monkeypatch.setattr(demo_campaign, "_import_analysis", ran.set)
    imports = demo_campaign.IdleImports(trials=4, workers=2)  # stopped before any trial ended
    imports.join()
    assert ran.is_set()
