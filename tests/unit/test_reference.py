"""Reference trajectories: reading, units, geodetic import, alignment, resampling, metrics.

Known signals throughout, so every expected number is exact or analytic.
"""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest

from airdropsim.analysis.reference import (
    Gap,
    ReferenceDataError,
    align_reference,
    check_gaps,
    enu_to_ground,
    find_gaps,
    geodetic_to_ground,
    ground_to_enu,
    interpolate_inside,
    read_reference,
    reference_from_columns,
    time_base,
)
from airdropsim.analysis.validation import axis_errors, model_errors, simulation_event_time
from airdropsim.results.trajectory import Trajectory


def write(tmp_path, text, name="ref.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def traj_from(t, x, y, z, model="multibody", summary=None):
    t = np.asarray(t, dtype=float)
    return Trajectory(
        model,
        {"t": t, "x": np.asarray(x, float), "y": np.asarray(y, float), "z": np.asarray(z, float)},
        summary or {},
    )


# --------------------------------------------------------------------------- reading


def test_plain_txyz_needs_no_header(tmp_path):
    p = write(tmp_path, "t,x,y,z\n0,0,500,0\n0.5,20,495,1\n1.0,38,489,2\n")
    ref = read_reference(p)
    assert ref.kind == "local"
    np.testing.assert_array_equal(ref.t, [0, 0.5, 1.0])
    np.testing.assert_array_equal(ref.columns["y"], [500, 495, 489])
    assert set(ref.columns) == {"x", "y", "z"}


def test_trajectory_csv_written_by_simulate_is_a_reference(tmp_path):
    t = np.linspace(0, 2, 41)
    cols = {
        "t": t,
        "x": 40 * t,
        "y": 500 - 10 * t,
        "z": 0 * t,
        "vx": 40 + 0 * t,
        "vy": -10 + 0 * t,
        "vz": 0 * t,
        "descent_rate": 10 + 0 * t,
        "pitch": -90 + t,
        "yaw": 0 * t,
        "roll": 0 * t,
        "riser_force": 100 + t,
    }
    path = Trajectory("multibody", cols).write_csv(tmp_path / "trajectory.csv")
    ref = read_reference(path)
    for k in ("x", "y", "z", "vx", "vy", "vz", "pitch", "yaw", "roll"):
        np.testing.assert_allclose(ref.columns[k], cols[k], rtol=1e-9, atol=1e-9)


def test_column_mapping_units_and_aliases(tmp_path):
    p = write(
        tmp_path,
        "# Note: free text with a colon is a comment\n"
        "# column: t = clock [ms]\n"
        "# column: x = range_ft [ft]\n"
        "# units: z=km\n"
        "clock,range_ft,height (ft),z,descent_rate [km/h],fix\n"
        "0,0,1000,0,36,3D\n"
        "500,100,990,0.001,36,3D\n",
    )
    # height is not mapped: 'height' is not a quantity, so y is missing
    with pytest.raises(ReferenceDataError, match="missing column"):
        read_reference(p)
    p = write(
        tmp_path,
        "# column: t = clock [ms]\n"
        "# column: x = range_ft [ft]\n"
        "# column: y = height\n"
        "# units: z=km\n"
        "clock,range_ft,height (ft),z,descent_rate [km/h],fix\n"
        "0,0,1000,0,36,3D\n"
        "500,100,990,0.001,36,3D\n",
    )
    ref = read_reference(p)
    np.testing.assert_allclose(ref.t, [0.0, 0.5])
    np.testing.assert_allclose(ref.columns["x"], [0.0, 30.48])
    np.testing.assert_allclose(ref.columns["y"], [304.8, 301.752])
    np.testing.assert_allclose(ref.columns["z"], [0.0, 1.0])
    np.testing.assert_allclose(ref.columns["vy"], [-10.0, -10.0])  # -descent_rate


def test_event_directive_in_the_time_unit(tmp_path):
    p = write(tmp_path, "# column: t [ms]\n# event: ejection=250\nt,x,y,z\n0,0,1,0\n500,1,1,0\n")
    assert read_reference(p).events == {"ejection": 0.25}
    p = write(tmp_path, "# event: ejection=2.5 [min]\nt,x,y,z\n0,0,1,0\n500,1,1,0\n")
    assert read_reference(p).events == {"ejection": 150.0}


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("x,y,z\n0,0,0\n1,1,1\n", "missing time column 't'"),
        ("t,x,y\n0,0,0\n1,1,1\n", "missing column(s) z"),
        ("t,a,b\n0,0,0\n1,1,1\n", "missing position columns"),
        ("# column: x [furlong]\nt,x,y,z\n0,0,0,0\n1,1,1,1\n", "unknown unit 'furlong'"),
        ("# units: t=fortnight\nt,x,y,z\n0,0,0,0\n1,1,1,1\n", "unknown unit 'fortnight'"),
        ("t,x,y,z\n0,0,0,0\n1,nan,1,1\n", "line 3: column 'x': nan"),
        ("t,x,y,z\n0,0,0,0\n1,,1,1\n", "an empty field"),
        ("t,x,y,z\n0,0,0,0\n1,abc,1,1\n", "'abc' is not a number"),
        ("t,x,y,z\n0,0,0,0\n0,1,1,1\n", "line 3: duplicate timestamp"),
        ("t,x,y,z\n0,0,0,0\n1,1,1,1\n0.5,1,1,1\n", "line 4: time goes backwards"),
        ("t,x,y,z\n0,0,0,0\n1,1,1\n", "3 fields, the header has 4"),
        ("# colum: x = a\nt,x,y,z\n0,0,0,0\n1,1,1,1\n", "did you mean '# column:'"),
        ("# column: altitud = a\nt,a,y,z\n0,0,0,0\n1,1,1,1\n", "unknown quantity 'altitud'"),
        ("# column: x = range\nt,x,y,z\n0,0,0,0\n1,1,1,1\n", "not in the header"),
        ("# column: x [m]\n# units: x=ft\nt,x,y,z\n0,0,0,0\n1,1,1,1\n", "conflicting units"),
        ("t,x,y,z\n0,0,0,0\n", "a reference needs at least 2"),
        ("# origin: latitude=1, longitude=2, altitude=3\nt,x,y,z\n0,0,0,0\n1,1,1,1\n", "origin"),
        ("# origin: latitude=1\nt,lat,lon,alt\n0,0,0,0\n1,0,0,1\n", "missing longitude"),
        ("# event: landing=3\nt,x,y,z\n0,0,0,0\n1,1,1,1\n", "unknown event 'landing'"),
        ("t,lat,lon,alt\n0,95,0,0\n1,0,0,1\n", "outside [-90, 90]"),
    ],
)
def test_bad_reference_files_give_one_line_errors(tmp_path, text, fragment):
    with pytest.raises(ReferenceDataError) as err:
        read_reference(write(tmp_path, text))
    msg = str(err.value)
    assert fragment in msg
    assert "\n" not in msg
    assert "ref.csv" in msg


def test_missing_file(tmp_path):
    with pytest.raises(ReferenceDataError, match="file not found"):
        read_reference(tmp_path / "nope.csv")


# --------------------------------------------------------------------------- geodetic

ORIGIN = (47.3977, 8.5456, 420.0)


@pytest.mark.parametrize("heading", [0.0, 90.0, 62.0, 180.0, 271.5])
def test_geodetic_import_matches_pymap3d_on_known_points(tmp_path, heading):
    """Points placed with pymap3d.enu2geodetic come back at their ENU, turned to the track."""
    enu = np.array(
        [[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 500.0], [-350, 820, 77]]
    )
    lat, lon, alt = pymap3d.enu2geodetic(enu[:, 0], enu[:, 1], enu[:, 2], *ORIGIN)
    lines = [
        f"# origin: latitude={ORIGIN[0]}, longitude={ORIGIN[1]}, altitude={ORIGIN[2]}",
        f"# track: {heading}",
        "t,lat,lon,alt",
    ]
    lines += [f"{i},{lat[i]:.12f},{lon[i]:.12f},{alt[i]:.6f}" for i in range(len(enu))]
    ref = read_reference(write(tmp_path, "\n".join(lines) + "\n"))
    psi = math.radians(heading)
    e, n, u = enu.T
    # along track = the unit vector (sin psi, cos psi) in (east, north); z = x cross up
    np.testing.assert_allclose(ref.columns["x"], e * math.sin(psi) + n * math.cos(psi), atol=1e-5)
    np.testing.assert_allclose(ref.columns["y"], u, atol=1e-5)
    np.testing.assert_allclose(ref.columns["z"], e * math.cos(psi) - n * math.sin(psi), atol=1e-5)
    # and directly against pymap3d's forward transform
    e2, n2, u2 = pymap3d.geodetic2enu(lat, lon, alt, *ORIGIN)
    x, y, z = enu_to_ground(e2, n2, u2, heading)
    np.testing.assert_allclose(ref.columns["x"], x, atol=1e-6)
    np.testing.assert_allclose(ref.columns["z"], z, atol=1e-6)


def test_frame_is_right_handed_with_z_right_of_track():
    # track east: right of the track is south; track north: right is east
    x, y, z = enu_to_ground([0.0], [-1.0], [0.0], 90.0)
    assert (x[0], z[0]) == pytest.approx((0.0, 1.0))
    x, y, z = enu_to_ground([1.0], [0.0], [0.0], 0.0)
    assert (x[0], z[0]) == pytest.approx((0.0, 1.0))
    # z = x cross y with y up, in ENU components
    for heading in (0.0, 33.0, 90.0, 200.0):
        ex = np.array(ground_to_enu(1.0, 0.0, 0.0, heading)).ravel()
        ey = np.array(ground_to_enu(0.0, 1.0, 0.0, heading)).ravel()
        ez = np.array(ground_to_enu(0.0, 0.0, 1.0, heading)).ravel()
        np.testing.assert_allclose(np.cross(ex, ey), ez, atol=1e-15)


def test_known_distances_on_the_ellipsoid():
    """0.001 deg of latitude / longitude at the equator (WGS84): 110.574 m and 111.319 m."""
    x, y, z = geodetic_to_ground([0.001, 0.0], [0.0, 0.001], [0.0, 0.0], (0.0, 0.0, 0.0), 0.0)
    assert x[0] == pytest.approx(110.574, abs=2e-3)  # north = along track for heading 0
    assert z[1] == pytest.approx(111.319, abs=2e-3)  # east = right of a northward track


def test_geodetic_velocities_are_turned_like_positions(tmp_path):
    text = (
        "# origin: latitude=47, longitude=8, altitude=400\n# track: 30\n"
        "t,lat,lon,alt,ve,vn,vu\n0,47,8,900,10,0,-5\n1,47.0001,8,895,10,0,-5\n"
    )
    ref = read_reference(write(tmp_path, text))
    psi = math.radians(30)
    np.testing.assert_allclose(ref.columns["vx"], 10 * math.sin(psi))
    np.testing.assert_allclose(ref.columns["vz"], 10 * math.cos(psi))
    np.testing.assert_allclose(ref.columns["vy"], -5.0)
    np.testing.assert_allclose(ref.columns["y"][0], 500.0, atol=1e-6)


def test_geodetic_without_origin_uses_the_first_sample(tmp_path):
    ref = read_reference(write(tmp_path, "t,lat,lon,alt\n0,47,8,900\n1,47.0001,8,895\n"))
    assert ref.origin == (47.0, 8.0, 900.0) and not ref.origin_given
    assert ref.columns["y"][0] == pytest.approx(0.0, abs=1e-9)
    assert ref.track_heading == 90.0
    assert any("first sample" in n for n in ref.notes)


# --------------------------------------------------------------------------- gaps


def test_gaps_are_found_and_refused_unless_allowed():
    t = np.r_[np.arange(0, 10, 0.1), np.arange(13, 20, 0.1)]
    ref = reference_from_columns(t, {"x": t, "y": t, "z": t})
    gaps = find_gaps(t)
    assert len(gaps) == 1 and gaps[0].t0 == pytest.approx(9.9) and gaps[0].t1 == 13.0
    with pytest.raises(ReferenceDataError, match="time gap of 3.1 s") as err:
        check_gaps(ref, None)
    assert "--max-gap" in str(err.value)
    with pytest.raises(ReferenceDataError, match="longer than --max-gap 2"):
        check_gaps(ref, 2.0)
    assert check_gaps(ref, 4.0) == gaps
    # irregular but gap-free sampling (jitter up to 3x the median) is not a gap
    rng = np.random.default_rng(0)
    t2 = np.cumsum(rng.uniform(0.05, 0.15, 200))
    assert find_gaps(t2) == []


# --------------------------------------------------------------------------- resampling


def test_interpolation_is_exact_on_linear_signals_and_stays_inside():
    t = np.array([0.0, 1.0, 2.5, 4.0])
    v = 3.0 * t - 1.0
    tn = np.array([0.0, 0.3, 2.0, 3.9, 4.0])
    np.testing.assert_allclose(interpolate_inside(t, v, tn), 3.0 * tn - 1.0)
    with pytest.raises(ValueError, match="outside the coverage"):
        interpolate_inside(t, v, [4.01])
    with pytest.raises(ValueError, match="outside the coverage"):
        interpolate_inside(t, v, [-0.1])
    with pytest.raises(ValueError, match="inside the gap"):
        interpolate_inside(t, v, [2.0], [Gap(1.0, 2.5, 3)])
    # the ends of a gap are real samples and may be used
    np.testing.assert_allclose(interpolate_inside(t, v, [1.0, 2.5], [Gap(1.0, 2.5, 3)]), [2, 6.5])


def test_time_base_is_the_overlap_without_gaps():
    ref_t = np.arange(-2.0, 10.01, 0.5)
    sim_t = np.arange(0.0, 8.001, 0.05)
    base = time_base(ref_t, sim_t)
    np.testing.assert_allclose(base, np.arange(0.0, 8.01, 0.5))
    base = time_base(ref_t, sim_t, [Gap(3.0, 5.0, 0)])
    assert not np.any((base > 3.0) & (base < 5.0)) and 3.0 in base and 5.0 in base
    uni = time_base(ref_t, sim_t, [Gap(3.0, 5.0, 0)], dt=0.2)
    assert uni[0] == 0.0 and uni[-1] == pytest.approx(8.0)
    assert not np.any((uni > 3.0 + 1e-9) & (uni < 5.0 - 1e-9))
    np.testing.assert_allclose(np.diff(uni[uni < 3.0]), 0.2)
    assert time_base(ref_t, sim_t + 100).size == 0


# --------------------------------------------------------------------------- alignment


def test_alignment_on_an_event_in_time_and_origin():
    """A reference that is the simulation shifted by 1000.3 s and (5, -2, 7) m."""
    sim_t = np.arange(0.0, 20.0001, 0.05)
    sx, sy, sz = 40 * np.exp(-sim_t / 3), 500 - 9 * sim_t, 0.3 * sim_t**2
    traj = traj_from(sim_t, sx, sy, sz)
    ref_t = np.arange(-1.0, 25.0, 0.2) + 0.037 + 1000.3
    tt = ref_t - 1000.3
    inside = (tt >= 0) & (tt <= 20)
    rx = np.where(inside, np.interp(tt, sim_t, sx), 0) + 5
    ry = np.where(inside, np.interp(tt, sim_t, sy), 0) - 2
    rz = np.where(inside, np.interp(tt, sim_t, sz), 0) + 7
    ref = reference_from_columns(ref_t, {"x": rx, "y": ry, "z": rz})
    sim_xyz = np.column_stack([sx, sy, sz])
    # file origin: time aligned, the offset stays in the errors
    al = align_reference(ref, sim_t, sim_xyz, event_time=1000.3, origin="file")
    assert al.alignment.time_offset == pytest.approx(-1000.3)
    errors, series = model_errors(al, traj)
    assert errors["t_start"] == pytest.approx(0.037, abs=1e-9)
    assert errors["mean_x"] == pytest.approx(-5, abs=0.05)
    assert errors["mean_z"] == pytest.approx(-7, abs=0.05)
    # event origin: translated onto the simulation at the event (t = 0, which the
    # reference covers: it starts at -1 s but its values there are not the sim's, so
    # use an event inside the clean part instead)
    ref2 = reference_from_columns(
        ref_t[inside], {"x": rx[inside], "y": ry[inside], "z": rz[inside]}
    )
    al2 = align_reference(
        ref2,
        sim_t,
        sim_xyz,
        event_time=1000.3 + 0.037 + 0.2,
        origin="event",
        simulation_event_time=0.237,
    )
    np.testing.assert_allclose(al2.alignment.position_offset, [-5, 2, -7], atol=0.05)
    errors2, _ = model_errors(al2, traj)
    assert errors2["max_abs"] < 0.05  # linear interpolation of a smooth signal at 0.05 s
    # the event outside the reference: origin alignment is refused, in one line
    with pytest.raises(ReferenceDataError, match="cannot align the origin"):
        align_reference(ref2, sim_t, sim_xyz, event_time=1000.0, origin="event")
    # no event given: the first sample is the ejection
    al3 = align_reference(ref2, sim_t, sim_xyz)
    assert al3.alignment.event_time_source == "first sample"
    with pytest.raises(ReferenceDataError, match="line_stretch"):
        align_reference(ref2, sim_t, sim_xyz, event="line_stretch")


def test_event_times_of_simulations():
    t = np.linspace(0.5, 3.0, 6)
    assert simulation_event_time(traj_from(t, t, t, t), "ejection") == 0.0
    assert simulation_event_time(traj_from(t, t, t, t), "line_stretch") == 0.0
    mission = {"events": {"line_stretch": {"t": 0.42}}}
    assert simulation_event_time(traj_from(t, t, t, t, summary=mission), "line_stretch") == 0.42
    handoff = {"initial_state_file": "state.json"}
    with pytest.raises(ReferenceDataError, match="external state"):
        simulation_event_time(traj_from(t, t, t, t, summary=handoff), "line_stretch")


# --------------------------------------------------------------------------- metrics


def test_axis_errors_of_known_signals():
    t = np.linspace(0.0, 10.0, 10001)
    ref = {"x": 40 * t, "y": 500 - 10 * t, "z": np.zeros_like(t)}
    sim = {"x": ref["x"] + 2.0, "y": ref["y"] + 3.0 * np.sin(2 * np.pi * t), "z": ref["z"] - 1.0}
    e = axis_errors(ref, sim)
    assert e["rms_x"] == pytest.approx(2.0) and e["max_abs_x"] == pytest.approx(2.0)
    assert e["rms_y"] == pytest.approx(3.0 / math.sqrt(2), rel=1e-3)
    assert e["max_abs_y"] == pytest.approx(3.0, rel=1e-6)
    assert e["rms_z"] == pytest.approx(1.0) and e["rms_z_percent"] is None  # no travel
    assert e["range_x"] == pytest.approx(400.0)
    assert e["rms_x_percent"] == pytest.approx(0.5)
    assert e["max_abs"] == pytest.approx(3.0, rel=1e-6)
    assert e["rms_3d"] == pytest.approx(math.sqrt(4 + 4.5 + 1), rel=1e-3)


def test_errors_at_the_model_points_and_gap_exclusion():
    sim_t = np.arange(0.0, 10.0001, 0.05)
    traj = traj_from(sim_t, 40 * sim_t, 500 - 10 * sim_t, 0 * sim_t)
    ref_t = np.r_[np.arange(0.0, 4.0, 0.1), np.arange(6.0, 10.0, 0.1)]
    ref = reference_from_columns(
        ref_t, {"x": 40 * ref_t - 1.0, "y": 500 - 10 * ref_t, "z": 0 * ref_t + 0.5}
    )
    al = align_reference(
        ref, sim_t, np.column_stack([traj["x"], traj["y"], traj["z"]]), max_gap=2.5
    )
    stab = {"t": 2.0, "x": 80.0, "y": 480.0, "z": 0.0}
    in_gap = {"t": 5.0, "x": 200.0, "y": 450.0, "z": 0.0}
    errors, _ = model_errors(al, traj, {"stabilization": stab, "release": in_gap})
    st = errors["at_stabilization"]
    assert st["dx"] == pytest.approx(1.0) and st["dz"] == pytest.approx(-0.5)
    assert st["dx_percent"] == pytest.approx(100 * 1.0 / 80.0)  # travel 79 - (-1) = 80 m
    assert errors["at_release"]["covered"] is False
    assert "gap" in errors["at_release"]["reason"]
    assert errors["n_samples"] == ref_t[ref_t <= 10.0].size
    assert errors["excluded_gaps"] == [[pytest.approx(3.9), 6.0]]
