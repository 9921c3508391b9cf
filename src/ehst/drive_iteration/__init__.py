"""Offline drive iteration (time-waveform replication) of a seismic test.

Run, measure the achieved acceleration, correct the drive through the estimated frequency
response, run again: D_{k+1}(f) = D_k(f) + G Hinv(f) (T(f) - A_k(f)) per axis
(:mod:`.correction`), with Hinv the regularised inverse of the FRF estimated from the runs
(:mod:`.frf`), until the test response spectrum of every axis sits in its band
(:mod:`.measures`). :mod:`.passes` is the loop over passes, independent of how a pass is run;
:mod:`.drive_files` writes each pass's drive as files the Reference FMU plays and
:mod:`.scenario_passes` runs a pass as a co-simulation. Pure numpy except the last two.
"""
