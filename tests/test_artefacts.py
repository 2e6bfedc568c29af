import numpy as np

from bonepose.artefacts import amplitude_limits, sinusoid, trial_generators
from bonepose.experiment import simulate_trial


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
        kind = model.segments[s].name.split("_")[0]
        assert lim[k] == cfg["artefact"]["amplitude_max_m"][kind]
    assert lim.max() == 0.03


def test_same_seed_same_bytes_and_trials_are_independent(model, truth, cfg):
    a = simulate_trial(model, truth, cfg, 3).markers
    b = simulate_trial(model, truth, cfg, 3).markers
    assert a.tobytes() == b.tobytes()
    # trial 3 does not depend on how many trials are run before it... but on the spawn count, which is config
    c = simulate_trial(model, truth, cfg, 4).markers
    assert a.tobytes() != c.tobytes()
    other = dict(cfg, seed=cfg["seed"] + 1)
    assert simulate_trial(model, truth, other, 3).markers.tobytes() != a.tobytes()


def test_artefact_statistics_match_the_model(truth):
    """Over many draws A is uniform on [0, A_max]: its mean is A_max / 2."""
    lim = np.full(10, 0.02)
    A = np.concatenate([sinusoid(g, lim, 1.0).amplitude.ravel() for g in trial_generators(1, 400)])
    assert abs(A.mean() - 0.01) < 5e-4
