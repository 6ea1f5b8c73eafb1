"""Arrival times of a wave front at probes, and the speed between two probes."""

import numpy as np


def arrival_time(times, values):
    """First time |value| reaches half of its peak, interpolated linearly between samples."""
    times, magnitude = np.asarray(times), np.abs(np.asarray(values))
    half = 0.5 * magnitude.max()
    if half == 0.0:
        return float("nan")
    k = int(np.argmax(magnitude >= half))
    if k == 0:
        return float(times[0])
    t0, t1, m0, m1 = times[k - 1], times[k], magnitude[k - 1], magnitude[k]
    return float(t0 + (half - m0) / (m1 - m0) * (t1 - t0))


def wave_speed(times, near, far, distance):
    """Speed of the front between two probes ``distance`` apart, and both arrival times."""
    t_near, t_far = arrival_time(times, near), arrival_time(times, far)
    return distance / (t_far - t_near), t_near, t_far
