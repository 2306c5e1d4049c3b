"""hopper-characterize on a tiny input: the rows it writes are the physics' own."""

from __future__ import annotations

import csv

from hopper_sim.science.characterize import main as characterize_main


def test_characterize_writes_one_row_per_omega_and_the_rotor_moves_the_tip(tmp_path, capsys):
    out = tmp_path / "char"
    argv = ["--omegas", "10,42.5", "--duration", "10", "--jobs", "1", "--out", str(out)]
    assert characterize_main(argv) == 0
    rows = list(csv.DictReader(open(out / "characterization.csv")))
    assert [float(r["omega_rad_s"]) for r in rows] == [10.0, 42.5]
    slow, fast = rows
    amp = [max(float(r[k]) for k in ("amp_x_m", "amp_y_m", "amp_z_m")) for r in rows]
    assert amp[1] > 10 * amp[0]  # the tip answers the rotor, not noise
    assert float(fast["D_m_m"]) > float(slow["D_m_m"])
    assert all(r["unstable"] == "0" for r in rows)
