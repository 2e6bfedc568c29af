from dataclasses import replace

import numpy as np

from bonepose.experiment.artefacts import amplitude_limits, sinusoid, trial_generators
from bonepose.experiment.simulation import simulate_trial, simulate_trials


def test_bounds_are_respected(model, truth, cfg):
    lim = amplitude_limits(model, cfg["artefact"]["amplitude_max_m"])
    w_max = 3 * 2 * np.pi * truth.gait_frequency_hz
    for rng in trial_generators(7, 50):
        a = sinusoid(rng, lim, w_max)
        assert np.all(a.amplitude >= 0) and np.all(a.amplitude <= lim[:, None])
        assert np.all(a.omega >= 0) and np.all(a.omega <= w_max)
        assert np.all(a.phase >= 0) and np.all(a.phase <= 2 * np.pi)
        assert np.all(np.abs(a.displacement(truth.time_s)) <= lim[None, :, None])


def test_limits_follow_segments(model, cfg):
    lim = amplitude_limits(model, cfg["artefact"]["amplitude_max_m"])
    for k, s in enumerate(model.marker_segment):
        kind = model.segments[s].kind
        assert lim[k] == cfg["artefact"]["amplitude_max_m"][kind]
    assert lim.max() == 0.03


def test_same_seed_same_bytes_and_each_trial_is_drawn_alone(model, truth, sim):
    """A trial drawn on its own is the same bytes as in the whole run (so jobs may run in any order), and the seed matters."""
    a = simulate_trial(model, truth, sim, 3).markers
    assert a.tobytes() == simulate_trial(model, truth, sim, 3).markers.tobytes()
    everything = simulate_trials(model, truth, sim)
    for k in (0, 3, sim.trials - 1):
        assert everything[k].markers.tobytes() == simulate_trial(model, truth, sim, k).markers.tobytes()
    assert a.tobytes() != everything[4].markers.tobytes()
    assert simulate_trial(model, truth, replace(sim, seed=sim.seed + 1), 3).markers.tobytes() != a.tobytes()


def test_artefact_statistics_match_the_model(truth):
    """Over many draws A is uniform on [0, A_max]: its mean is A_max / 2."""
    lim = np.full(10, 0.02)
    A = np.concatenate([sinusoid(g, lim, 1.0).amplitude.ravel() for g in trial_generators(1, 400)])
    assert abs(A.mean() - 0.01) < 5e-4
