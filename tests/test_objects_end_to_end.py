"""A user's own object end to end: a scan-like mesh (a triangle soup in millimetres with noise, a hole
and an origin far off) goes through ``objects add``, ``objects check``, ``collect`` in
physics beside a built-in object, and ``identify`` on the replay; its contacts lie on
the scanned surface, and the database records and checks its model's hashes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from haptic_drake.cli import main
from haptic_drake.data import load
from haptic_drake.data.database import GraspDatabaseError
from tests.support.scan import scan_like_cylinder

RADIUS, HEIGHT = 0.035, 0.09


def _distance_to_cylinder(p_O: np.ndarray) -> np.ndarray:
    """Unsigned distance of points (O frame) to the closed cylinder's surface."""
    q = np.stack([np.hypot(p_O[:, 0], p_O[:, 1]) - RADIUS,
                  np.abs(p_O[:, 2] - HEIGHT / 2) - HEIGHT / 2], axis=1)
    sdf = np.minimum(q.max(axis=1), 0.0) + np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return np.abs(sdf)


@pytest.mark.slow
def test_a_scan_goes_from_mesh_file_to_an_identified_object(tmp_path, capsys):
    scan = tmp_path / "scans" / "can.stl"
    scan.parent.mkdir()
    scan_like_cylinder(scan, radius_mm=1000 * RADIUS, height_mm=1000 * HEIGHT)
    cat = tmp_path / "my_objects.yaml"
    assert main(["objects", "add", str(cat), "--mesh", str(scan), "--units", "mm",
                 "--id", "901_scan_can", "--alias", "scan_can", "--mass", "0.3"]) == 0
    assert "scans/can.stl" in cat.read_text()  # relative to the catalogue file
    capsys.readouterr()
    assert main(["objects", "check", str(cat), "--yaws", "2", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    result = report["objects"]["901_scan_can"]
    assert result["stands"]["ok"] and result["grasps"]["rate"] == 1.0
    db_path = tmp_path / "mine.npz"
    assert main(["collect", "--catalog", str(cat), "--objects", "tuna_can,scan_can",
                 "--poses", "ring:4", "--out", str(db_path)]) == 0
    capsys.readouterr()

    db = load(db_path)  # the catalogue is active: its model hashes are checked
    assert db.objects == ("007_tuna_fish_can", "901_scan_can")
    assert {"ycb/901_scan_can/901_scan_can.sdf", "ycb/901_scan_can/901_scan_can.obj"} <= set(db.model_hashes)
    rows = db.rows_of("901_scan_can")
    assert db.valid[rows].all()  # three fingers at every yaw
    p_O = []
    for i in rows:
        X_OP = np.linalg.inv(db.X_PO[i])
        p_O += [X_OP[:3, :3] @ p + X_OP[:3, 3] for p in db.position[i]]
    assert _distance_to_cylinder(np.array(p_O)).max() < 1.5e-3  # on the scanned surface

    for name, expected in (("scan_can", "901_scan_can"), ("tuna_can", "007_tuna_fish_can")):
        assert main(["identify", "--catalog", str(cat), "--object", name, "--train",
                     str(db_path), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["objects"] == ["007_tuna_fish_can", "901_scan_can"]
        assert out["decision"] == expected

    # The recorded hash is checked: a model changed behind the database's back is named.
    obj = tmp_path / "my_objects_models" / "901_scan_can" / "901_scan_can.obj"
    obj.write_text(obj.read_text() + "# edited\n")
    with pytest.raises(GraspDatabaseError, match="901_scan_can.obj"):
        load(db_path)
    assert main(["db", "info", "--catalog", str(cat), "--strict", str(db_path)]) == 1
