"""Crack length, tip speed and forerunning events (pdflow.analysis.cracks) on synthetic broken
fractions whose answers are known, and the section-6 figures (fracture_plots)."""

import json

import matplotlib.image
import numpy as np
import pytest

from pdflow.analysis.cracks import CrackTracker
from pdflow.analysis.fracture_plots import plot_crack_lengths, plot_field_maps

DX = 2.5e-3          # paper grid spacing
NX = 400             # W/2 = 1 m
A0_COLUMNS = 20      # a0 = 0.05 m
STEP = 1e-6          # history interval [s]


def continuous_crack(x_tip):
    """Broken fraction of a clean crack cut up to x_tip: each column's cut share of its width."""
    left = np.arange(NX) * DX
    return np.clip((x_tip - left) / DX, 0.0, 1.0)


def column_crack(n_main, zones=(), front=0.3):
    """Columns [0, n_main) broken, the next one partly (``front``, below the threshold), and
    the detached zones [s, e) broken."""
    fraction = np.zeros(NX)
    fraction[:n_main] = 1.0
    fraction[n_main] = front
    for s, e in zones:
        fraction[s:e] = 1.0
    return fraction


def test_growing_crack_gives_its_length_and_speed():
    """A tip moving at v = 800 m/s from a0: the length is the tip rounded to the nearest
    column edge (a column is cut once the tip passes its centre), and the windowed fit
    recovers v."""
    v = 800.0
    tracker = CrackTracker(DX)
    times = np.arange(1001) * STEP
    for t in times:
        tracker.update(t, continuous_crack(A0_COLUMNS * DX + v * t))
    t, lengths = tracker.lengths()
    expected = np.floor((A0_COLUMNS * DX + v * times) / DX + 0.5) * DX
    assert np.array_equal(t, times)
    assert np.max(np.abs(lengths - expected)) < 1e-12
    assert lengths[0] == pytest.approx(0.05) and lengths[-1] == pytest.approx(0.85)
    _, speed = tracker.tip_speed()
    error = np.abs(speed / v - 1.0)
    summary = tracker.summary()
    print(f"\ngrowing crack: final length {summary['crack_length_final']:.4f} m, speed "
          f"window {summary['speed_window']:.1e} s, windowed speed error max {error.max():.2%}, "
          f"mean speed {summary['mean_tip_speed']:.1f}, max {summary['max_tip_speed']:.1f} m/s")
    assert error.max() < 0.03
    assert summary["mean_tip_speed"] == pytest.approx(v, rel=0.01)
    assert summary["max_tip_speed"] == pytest.approx(v, rel=0.03)
    assert summary["forerunning_events"] == []
    # A window of a few updates sees the staircase: the fit is then far from v somewhere.
    _, raw = tracker.tip_speed(window=2.5 * STEP)
    assert np.nanmax(np.abs(raw / v - 1.0)) > 0.5


def forerunning_history(tracker):
    """The main crack advances one column every 3 updates from 20 columns. At update 400
    (tip at column 153) a 3-column zone appears at columns [157, 160), 4 columns ahead; it
    then grows to the right one column every 10 updates. The main crack reaches column 157
    at update 411 (20 + 411 // 3 = 157) and the two merge."""
    for k in range(500):
        n_main = A0_COLUMNS + k // 3
        zones = [(157, 160 + (k - 400) // 10)] if k >= 400 else []
        tracker.update(k * STEP, column_crack(n_main, zones))


def test_detached_zone_is_one_event_with_its_time_distance_and_join():
    tracker = CrackTracker(DX)
    forerunning_history(tracker)
    events = tracker.events()
    print(f"\nforerunning events: {events}")
    assert len(events) == 1
    event = events[0]
    assert event["time"] == pytest.approx(400 * STEP)
    assert event["tip"] == pytest.approx(153 * DX)
    assert event["zone_start"] == pytest.approx(157 * DX)
    assert event["zone_end"] == pytest.approx(160 * DX)
    assert event["distance_ahead"] == pytest.approx(4 * DX)
    assert event["joined_at"] == pytest.approx(411 * STEP)
    # After the merge the crack length includes the zone: at update 411 the run [0, 157) joins
    # [157, 161) (the zone grew at update 410) and the tip jumps from column 156 to 161.
    _, lengths = tracker.lengths()
    assert lengths[410] == pytest.approx(156 * DX)
    assert lengths[411] == pytest.approx(161 * DX)
    summary = tracker.summary()
    assert json.loads(json.dumps(summary, allow_nan=False)) == summary
    assert summary["forerunning_events"][0]["distance_ahead"] == pytest.approx(0.01)


def test_running_advance_leaves_out_the_zone_a_join_jumps_over():
    """In forerunning_history the tip cuts one column every 3 updates; the join at update 411
    adds the zone's 4 columns [157, 161) at once. The running advance is the 166 columns the
    main crack grew less those 4, and its speed the tip's own dx / (3 updates); the length's
    speed is higher where the window holds the jump."""
    tracker = CrackTracker(DX)
    forerunning_history(tracker)
    summary = tracker.summary()
    assert summary["crack_length_final"] == pytest.approx((A0_COLUMNS + 166) * DX)
    assert summary["running_advance"] == pytest.approx((166 - 4) * DX)
    own = DX / (3 * STEP)
    assert summary["max_running_speed"] == pytest.approx(own, rel=0.03)
    assert summary["max_tip_speed"] > 1.15 * own
    restored = CrackTracker.from_dict(tracker.to_dict())
    assert restored.summary() == summary


def test_rayleigh_warning_tells_a_join_from_a_running_tip():
    from pdflow.observers.crack import Crack
    speed = {"rayleigh_speed": 1800.0, "max_trailing": 3600.0, "max_over_rayleigh": 2.0,
             "max_running": 900.0, "running_over_rayleigh": 0.5}
    joined, = Crack.warnings(None, {"tip_speed": speed})
    assert "by joining damage zones" in joined and "at most 900 m/s" in joined
    speed.update(max_running=2700.0, running_over_rayleigh=1.5)
    running, = Crack.warnings(None, {"tip_speed": speed})
    assert "cut the line at up to 2700 m/s, 1.50 times" in running
    speed.update(max_trailing=900.0, max_over_rayleigh=0.5, max_running=900.0,
                 running_over_rayleigh=0.5)
    assert Crack.warnings(None, {"tip_speed": speed}) == []


def test_zone_not_yet_joined_has_no_join_time():
    tracker = CrackTracker(DX)
    for k in range(405):
        zones = [(157, 160)] if k >= 400 else []
        tracker.update(k * STEP, column_crack(A0_COLUMNS + k // 3, zones))
    assert [e["joined_at"] for e in tracker.events()] == [None]


def test_growth_without_detaching_is_no_event():
    """The main crack bursts ahead by 30 columns at once, then a zone grows from its tip, and
    a known zone grows to the left until it touches the main crack: none is a new zone."""
    tracker = CrackTracker(DX)
    tracker.update(0.0, column_crack(20))
    tracker.update(1 * STEP, column_crack(50))
    tracker.update(2 * STEP, column_crack(50, zones=[(80, 82)]))     # the one event
    for k, start in enumerate(range(79, 50, -1)):
        tracker.update((3 + k) * STEP, column_crack(50, zones=[(start, 82)]))
    events = tracker.events()
    assert len(events) == 1
    assert events[0]["distance_ahead"] == pytest.approx(30 * DX)
    # The zone reaches column 51 at start = 51; joined once the run spans [0, 82).
    tracker.update(40 * STEP, column_crack(50, zones=[(50, 82)]))
    assert tracker.events()[0]["joined_at"] == pytest.approx(40 * STEP)
    assert tracker.lengths()[1][-1] == pytest.approx(82 * DX)


def test_second_zone_ahead_is_a_second_event_and_small_zones_wait():
    """With min_zone_columns = 2, a single cracked column is not a zone; it becomes an event
    when it reaches 2 columns. A later zone beyond the first is a second event."""
    tracker = CrackTracker(DX, min_zone_columns=2)
    tracker.update(0.0, column_crack(20))
    tracker.update(STEP, column_crack(20, zones=[(30, 31)]))
    assert tracker.events() == []
    tracker.update(2 * STEP, column_crack(20, zones=[(30, 32)]))
    tracker.update(3 * STEP, column_crack(21, zones=[(30, 33), (40, 42)]))
    events = tracker.events()
    assert [e["time"] for e in events] == pytest.approx([2 * STEP, 3 * STEP])
    assert [e["distance_ahead"] for e in events] == pytest.approx([10 * DX, 19 * DX])
    assert [e["zone_end"] for e in events] == pytest.approx([32 * DX, 42 * DX])


def test_threshold_at_exactly_one_half():
    """0.5 cuts a column, the next float below 0.5 does not, NaN does not; one uncracked
    column is enough to detach a zone (distance_ahead = dx)."""
    below = np.nextafter(0.5, 0.0)
    fraction = np.zeros(NX)
    fraction[:5] = [1.0, 1.0, 0.5, below, 0.5]
    fraction[5] = np.nan
    fraction[6] = 0.5
    tracker = CrackTracker(DX)
    assert tracker.update(0.0, fraction) == pytest.approx(3 * DX)
    events = tracker.events()
    assert [(e["zone_start"], e["zone_end"]) for e in events] == \
        pytest.approx([(4 * DX, 5 * DX), (6 * DX, 7 * DX)])
    assert events[0]["distance_ahead"] == pytest.approx(DX)
    # A lower threshold takes the 'below' column and so joins the first zone to the crack.
    assert CrackTracker(DX, threshold=0.4).update(0.0, fraction) == pytest.approx(5 * DX)
    assert CrackTracker(DX, threshold=0.6).update(0.0, fraction) == pytest.approx(2 * DX)


def test_no_crack_at_the_symmetry_line_has_zero_length_and_times_must_increase():
    tracker = CrackTracker(DX)
    assert tracker.update(0.0, np.zeros(NX)) == 0.0
    assert tracker.summary()["mean_tip_speed"] == 0.0
    with pytest.raises(ValueError):
        tracker.update(0.0, np.zeros(NX))
    with pytest.raises(ValueError):
        tracker.update(STEP, np.zeros(NX + 1))


@pytest.mark.slow
def test_field_maps_have_one_panel_per_time_and_one_colorbar(tmp_path):
    nx, ny = 80, 32
    x = (np.arange(nx) + 0.5) * 0.0125
    y = (np.arange(ny) + 0.5) * 0.0125
    times = [2.77e-4, 4.42e-4, 8e-4, 1e-3]
    fields = {t: np.outer(np.ones(ny), np.linspace(0.0, k + 1.0, nx)) for k, t in
              enumerate(times)}
    path = tmp_path / "pressure.png"
    fig = plot_field_maps(path, x, y, fields, "pore pressure [Pa]", "coolwarm")
    panels, colorbar = fig.axes[:-1], fig.axes[-1]
    assert len(fig.axes) == 5
    assert [ax.get_aspect() for ax in panels] == [1.0] * 4
    assert panels[0].get_title() == r"pore pressure at $2.77\times10^{-4}$ s"
    assert r"$1\times10^{-3}$ s" in panels[3].get_title()
    # Unset limits span all panels: 0 to the largest field's maximum, 4.
    assert colorbar.get_ylim() == pytest.approx((0.0, 4.0))
    image = matplotlib.image.imread(path)
    assert path.stat().st_size > 10000 and image.shape[0] > image.shape[1]
    damage = plot_field_maps(tmp_path / "damage.png", x, y, list(fields.items())[:2],
                             "damage", "viridis", vmin=0.0, vmax=1.0)
    assert len(damage.axes) == 3 and damage.axes[-1].get_ylim() == pytest.approx((0.0, 1.0))
    with pytest.raises(ValueError):
        plot_field_maps(tmp_path / "bad.png", x, y, {0.0: np.zeros((nx, ny))}, "p", "viridis")


def test_crack_length_figure_marks_events_and_output_times(tmp_path):
    tracker = CrackTracker(DX)
    forerunning_history(tracker)
    times, lengths = tracker.lengths()
    marks = [100 * STEP, 405 * STEP, 499 * STEP]
    cases = [{"label": "case 1", "times": times, "lengths": lengths,
              "events": tracker.events(), "marks": marks},
             {"label": "case 2", "times": times, "lengths": 0.5 * lengths, "events": [],
              "marks": []}]
    path = tmp_path / "crack_lengths.png"
    fig = plot_crack_lengths(path, cases)
    assert len(fig.axes) == 1 and path.stat().st_size > 10000
    lines = {line.get_gid(): line for line in fig.axes[0].get_lines()}
    assert set(lines) == {"case 1:length", "case 1:events", "case 1:zones", "case 1:marks",
                          "case 2:length"}
    # Solid dots sit on the staircase: 20 + k // 3 columns at update k.
    assert lines["case 1:marks"].get_ydata() == pytest.approx(
        [(20 + 33) * DX, (20 + 135) * DX, (20 + 166) * DX])
    assert lines["case 1:events"].get_xdata() == pytest.approx([400 * STEP])
    assert lines["case 1:events"].get_ydata() == pytest.approx([153 * DX])
    assert lines["case 1:zones"].get_ydata() == pytest.approx([153 * DX, 160 * DX])
    legend = [text.get_text() for text in fig.axes[0].get_legend().get_texts()]
    assert legend == ["case 1", "forerunning event", "case 2"]


def test_front_arrivals_name_what_carried_the_front():
    from pdflow.analysis.fronts import front_arrivals
    t = np.linspace(0.0, 1e-3, 1001)
    a0, c_p, c_R, D = 0.05, 3000.0, 1800.0, 100.0
    running = a0 + 900.0 * t                    # half the Rayleigh speed
    waved = np.minimum(a0 + 2500.0 * t, 1.0)    # between c_R and c_p
    rows = front_arrivals(t, running, a0, (0.2, 0.5), c_p, c_R, D)
    assert [r["carried_by"] for r in rows] == ["running tip", "running tip"]
    assert rows[0]["time"] == pytest.approx(0.15 / 900.0, abs=1e-6)
    rows = front_arrivals(t, waved, a0, (0.5,), c_p, c_R)
    assert rows[0]["carried_by"] == "wave" and rows[0]["diffusion"] is None
    # faster than the P wave, but behind a fast diffusion front
    diffused = a0 + 4000.0 * t
    rows = front_arrivals(t, diffused, a0, (0.45,), c_p, c_R, 1e5)
    assert rows[0]["carried_by"] == "pore pressure"
    assert front_arrivals(t, running, a0, (2.0,), c_p, c_R) == []


def test_damage_at_the_far_side_is_edge_damage_not_forerunning():
    """A zone within edge_columns of the far side (a reflection's work) is reported apart,
    never as an event, and the damage front stops before it; a zone further in is an event."""
    tracker = CrackTracker(0.01, edge_columns=2)
    fraction = np.zeros(20)
    fraction[:5] = 1.0
    tracker.update(1e-4, fraction)
    fraction[18:] = 1.0                      # the last two columns: at the edge
    tracker.update(2e-4, fraction)
    assert tracker.events() == []
    assert tracker.front() == pytest.approx(0.05)
    fraction[10:12] = 1.0                    # inside: a forerunning zone
    tracker.update(3e-4, fraction)
    summary = tracker.summary()
    assert [e["zone_start"] for e in summary["forerunning_events"]] == [pytest.approx(0.10)]
    assert summary["edge_damage"] == [{"time": 2e-4, "zone_start": pytest.approx(0.18),
                                       "zone_end": pytest.approx(0.20)}]
    assert tracker.front() == pytest.approx(0.12)
    restored = CrackTracker.from_dict(tracker.to_dict())
    assert restored.summary() == summary and restored.front() == tracker.front()


def test_maps_follow_the_tip_and_mark_it_and_the_zones(tmp_path):
    from pdflow.analysis.fracture_plots import DAMAGE_LEVELS, damage_norm
    nx, ny = 100, 20
    x, y = (np.arange(nx) + 0.5) * 0.01, (np.arange(ny) + 0.5) * 0.01
    fields = {1e-4: np.zeros((ny, nx)), 2e-4: np.full((ny, nx), 0.39)}
    windows = [(0.0, 0.4), (0.3, 0.7)]
    marks = [{"tip": 0.1, "zones": [], "y": 0.1}, {"tip": 0.4, "zones": [(0.5, 0.55)], "y": 0.1}]
    fig = plot_field_maps(tmp_path / "d.png", x, y, fields, "damage", "viridis", windows=windows,
                          marks=marks, norm=damage_norm())
    axes = fig.axes[:2]
    assert [ax.get_xlim() for ax in axes] == windows
    assert [len([a for a in ax.lines if a.get_gid() == "zone"]) for ax in axes] == [0, 1]
    assert all(any(a.get_gid() == "tip" for a in ax.lines) for ax in axes)
    # 0.39 (beside a cracked line) lies in a band of its own, apart from 1/18 and from 1/2
    band = np.searchsorted(DAMAGE_LEVELS, [1 / 18, 0.39, 0.5]) - 1
    assert len(set(band)) == 3
