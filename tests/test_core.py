"""The core: model facts, reflex laws, delays, energy, and the trial against the published numbers."""
import math

import mujoco
import numpy as np
import pytest

from reflexlib.physics import controller as C
from reflexlib.physics import params as P
from reflexlib.physics.energy import (MuscleConstants, MuscleSensors, f_a, f_m, g_length, metabolic_rate,
                                      muscle_masses)
from reflexlib.physics.model import BODIES, Body, build_model, mjcf
from reflexlib.physics.sim import pelvis_low, stopped
from reflexlib.physics.trial import Noise, Setup, TrialTerms, evaluate, run_trial, walker_for

# ---- model ---------------------------------------------------------------------------------------


def test_model_facts():
    m = build_model("normal")
    assert (m.nq, m.nv, m.nu, m.ntendon) == (11, 11, 16, 16)
    assert m.opt.timestep == 0.00125 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert math.isclose(m.body_mass.sum(), 80.1, rel_tol=1e-12)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)]
    assert names == [f"{mu}_{s}" for s in "rl" for mu in ("HFL", "GLU", "VAS", "SOL", "GAS", "TA", "HAM", "RF")]
    assert list(m.actuator_gainprm[:8, 2]) == [2000, 1500, 6000, 4000, 1500, 800, 3000, 1000]
    toe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "toe_joint_r")
    assert m.jnt_stiffness[toe] == 30
    # body geoms touch the floor and never each other
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    for g in range(m.ngeom):
        if g != floor:
            assert m.geom_contype[g] == 1 and m.geom_conaffinity[g] == 0
    # no camera body on a slide joint: the only bodies are the physical ones
    assert m.nbody == 11 and m.ncam == 1


def test_short_body_comes_from_the_same_generator():
    n, s = build_model("normal"), build_model("short")
    # the published masses scale by 0.8 (torso 42.8, thigh 6.8, ...); the 0.1 kg pelvis point does not
    assert math.isclose(s.body_mass.sum(), 64.0 + 0.1, rel_tol=1e-12)
    foot = mujoco.mj_name2id(s, mujoco.mjtObj.mjOBJ_BODY, "foot_r")
    assert math.isclose(s.body_pos[foot][2], -0.32)     # 0.4 x 0.8, the shank box ends at -0.36
    pelvis = mujoco.mj_name2id(s, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
    assert math.isclose(s.body_pos[pelvis][2], 0.772)
    assert np.array_equal(n.actuator_gainprm[:, 2], s.actuator_gainprm[:, 2])   # strengths stay
    assert np.array_equal(n.actuator_lengthrange, s.actuator_lengthrange)
    assert BODIES["short"].mass == 64 and mjcf("short") != mjcf("normal")


@pytest.mark.parametrize("body, tol", [("normal", 1e-9), ("short", 5e-6)])
def test_reference_lengths_are_the_tendon_lengths_at_qpos_zero(body, tol):
    """docs/model.md's l0 are the published models' muscle-tendon lengths at qpos = 0: a check of
    the whole muscle geometry (sites, wraps, segment lengths, the short body's own placements)."""
    m = build_model(body)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    err = np.abs(d.ten_length - np.tile(BODIES[body].l0, 2))
    assert err.max() < tol, dict(zip(range(16), err.round(7)))


def test_the_short_body_places_what_the_published_model_places():
    """The published short body's departures from the 0.8 scaling (docs/model.md): the torso
    keeps its width, the sole, heel, toe and SOL/TA sites sit where its file puts them, and the
    plain 0.8 scaling of the same body differs exactly there."""
    s, plain = build_model("short"), build_model(Body.scaled(0.8, mass=64.0))

    def geom(m, name, field):
        return getattr(m, field)[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)]

    def site(m, name):
        return m.site_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)]

    assert np.allclose(geom(s, "torso", "geom_size"), [0.05, 0.05, 0.32])
    assert np.allclose(geom(plain, "torso", "geom_size"), [0.04, 0.05, 0.32])
    assert np.allclose(site(s, "heel_r"), [-0.056, 0, -0.03])
    assert np.allclose(site(s, "mid_l"), [0.04, 0, -0.016])
    assert np.allclose(site(s, "shank_back_bottom_r"), [-0.024, 0, -0.144])
    assert np.allclose(site(plain, "heel_r"), [-0.048, 0, -0.024])
    toe = mujoco.mj_name2id(s, mujoco.mjtObj.mjOBJ_BODY, "toe_r")
    assert np.allclose(s.body_pos[toe], [0.10, 0, -0.04])
    assert np.allclose(plain.body_pos[toe], [0.108, 0, -0.04])


def test_the_short_body_has_no_pelvis_height_fall():
    """The published short-body environment falls by contact only (docs/objective.md); the normal
    body and a plainly scaled one keep the pelvis test, scaled."""
    assert pelvis_low(BODIES["short"]) == -math.inf
    assert pelvis_low(BODIES["normal"]) == -0.9
    assert math.isclose(pelvis_low(Body.scaled(0.9)), -0.81)
    with pytest.raises(ValueError, match="unknown element"):
        Body.scaled(0.9, placement=(("knee", (0, 0)),))


def test_short_body_and_double_delay_gaits_walk():
    """The robustness conditions' own gaits (docs/controller.md) walk their whole trial."""
    for setup, x in ((Setup.short_body(), P.SHORT_BODY_GAIT), (Setup.double_delay(), P.DOUBLE_DELAY_GAIT)):
        r = evaluate(x, 1.25, setup=setup)
        assert r.walked, (setup.name, r)


def test_unknown_body_is_refused():
    with pytest.raises(ValueError, match="unknown body"):
        build_model("tall")


# ---- reflex laws on hand-computed inputs ---------------------------------------------------------

def _history(rows=5, seed=0):
    rng = np.random.default_rng(seed)
    h = rng.uniform(0.1, 0.9, size=(rows, C.NOBS))
    return h


def _x(h, head, k, i):
    return h[(head - k) % h.shape[0], i]


def _p(seed=1):
    rng = np.random.default_rng(seed)
    lo, hi = P.BOUNDS[:, 0], P.BOUNDS[:, 1]
    return lo + rng.uniform(0.2, 0.8, size=P.N) * (hi - lo)


def _pos(x):
    return max(0.0, x)


@pytest.mark.parametrize("si", [False, True])
@pytest.mark.parametrize("knee_clause", [False, True])
def test_stance_law(si, knee_clause):
    p, h, head, o = _p(), _history(), 3, C.LEG   # left leg: the block at LEG
    q = dict(zip(P.NAMES, p))
    dl, dm, ds = 4, 2, 1
    # the VAS knee clause: θ_k[m] above or below phi_k_off
    h[(head - dm) % 5, o + C.OTK] = q["phi_k_off"] + (0.05 if knee_clause else -0.05)
    out = np.zeros(8)
    C.stance_law(p, h, head, o, si, C.Delays(dl, dm, ds), out)
    F = lambda m, k: _x(h, head, k, o + C.OF + m)  # noqa: E731
    l_TA = _x(h, head, dl, o + C.OL + C.TA)
    th_k = _x(h, head, dm, o + C.OTK)
    th_t, dth_t = _x(h, head, ds, C.OTT), _x(h, head, ds, C.ODT)
    exp = {
        "SOL": q["p_SOL"] + q["G_SOL"] * F(C.SOL, dl),
        "TA": q["p_TA"] + _pos(q["G_TA_stance"] * (l_TA - q["l_off_TA_stance"])) - q["G_SOL_TA"] * F(C.SOL, dl),
        "GAS": q["p_GAS"] + q["G_GAS"] * F(C.GAS, dl),
        "VAS": q["p_VAS"] + q["G_VAS"] * F(C.VAS, dm) - (q["k_phi"] * (th_k - q["phi_k_off"]) if knee_clause else 0),
        "HAM": q["p_HAM"] + _pos(q["kp_HAM"] * (th_t - q["theta_ref"]) + q["kd_HAM"] * dth_t),
        "RF": q["p_RF"],
        "GLU": q["p_GLU"] + _pos(q["kp_GLU"] * (th_t - q["theta_ref"]) + q["kd_GLU"] * dth_t),
        "HFL": q["p_HFL"] + _pos(q["kp_HFL"] * (q["theta_ref"] - th_t) + q["kd_HFL"] * dth_t),
    }
    if si:
        exp["VAS"] -= q["delta_S_VAS"]
        exp["RF"] += q["delta_S_RF"]
        exp["GLU"] -= q["delta_S_GLU"]
        exp["HFL"] += q["delta_S_HFL"]
    got = dict(zip(("HFL", "GLU", "VAS", "SOL", "GAS", "TA", "HAM", "RF"), out))
    for k in exp:
        assert got[k] == pytest.approx(exp[k], abs=1e-14), k


@pytest.mark.parametrize("sp", [False, True])
def test_swing_law(sp):
    p, h, head, o = _p(2), _history(seed=3), 1, 0
    q = dict(zip(P.NAMES, p))
    dl, dm, ds, tar = 4, 2, 1, 0.7
    out = np.zeros(8)
    C.swing_law(p, h, head, o, sp, tar, C.Delays(dl, dm, ds), out)
    F = lambda m, k: _x(h, head, k, o + C.OF + m)  # noqa: E731
    L = lambda m, k: _x(h, head, k, o + C.OL + m)  # noqa: E731
    th_t = _x(h, head, ds, C.OTT)
    exp = {
        "SOL": q["q_SOL"], "GAS": q["q_GAS"], "VAS": q["q_VAS"], "RF": q["q_RF"],
        "TA": q["q_TA"] + _pos(q["G_TA_swing"] * (L(C.TA, dl) - q["l_off_TA_swing"])),
        "HAM": q["q_HAM"] + q["G_HAM"] * F(C.HAM, ds),
        "GLU": q["q_GLU"] + q["G_GLU"] * F(C.GLU, ds),
        "HFL": (q["q_HFL"] + _pos(q["G_HFL"] * (L(C.HFL, ds) - q["l_off_HFL"]))
                - _pos(q["G_HAMHFL"] * (L(C.HAM, ds) - q["l_off_HAM"])) + q["k_lean"] * (th_t - q["theta_ref"])),
    }
    if sp:
        th_k, dth_k = _x(h, head, dm, o + C.OTK), _x(h, head, dm, o + C.ODK)
        th_h, dth_h = _x(h, head, dm, o + C.OTH), _x(h, head, dm, o + C.ODH)
        exp["VAS"] += _pos(q["kp_SP_VAS"] * (q["phi_k_off_SP"] - th_k) - q["kd_SP_VAS"] * dth_k)
        exp["GLU"] += _pos(q["kp_SP_GLU"] * (th_h - tar) + q["kd_SP_GLU"] * dth_h)
        exp["HFL"] += _pos(q["kp_SP_HFL"] * (tar - th_h) - q["kd_SP_HFL"] * dth_h)
    got = dict(zip(("HFL", "GLU", "VAS", "SOL", "GAS", "TA", "HAM", "RF"), out))
    for k in exp:
        assert got[k] == pytest.approx(exp[k], abs=1e-14), k


def test_flags_si_right_first_and_sp():
    p = P.REFERENCE_GAIT.copy()
    obs = np.zeros(C.NOBS)
    si, sp = np.zeros(2, np.int64), np.zeros(2, np.int64)
    # both legs in stance and behind d_DS: only the right leg holds SI
    obs[C.OTH] = obs[C.LEG + C.OTH] = p[P.INDEX["d_DS"]] - 0.1
    C.flags(p, obs, np.array([1, 1]), si, sp)
    assert list(si) == [1, 0] and list(sp) == [0, 0]
    # right leg in swing: the left leg may hold it
    C.flags(p, obs, np.array([0, 1]), si, sp)
    assert list(si) == [0, 1]
    # swing legs ahead of d_SP prepare for stance, each on its own
    obs[C.OTH] = p[P.INDEX["d_SP"]] + 0.1
    obs[C.LEG + C.OTH] = p[P.INDEX["d_SP"]] - 0.1
    C.flags(p, obs, np.array([0, 0]), si, sp)
    assert list(sp) == [1, 0] and list(si) == [0, 0]


def test_simbicon_target_on_sp_onset_only():
    p = P.REFERENCE_GAIT.copy()
    q = dict(zip(P.NAMES, p))
    h = np.zeros((5, C.NOBS))
    head = 4
    h[0, C.OD], h[0, C.OVX] = 0.3, 1.1          # k = 4 steps before the newest: SIMBICON's delay
    h[head, C.OTH] = q["d_SP"] + 0.2            # right leg swing, past d_SP
    h[head, C.LEG + C.OTH] = 0.0
    touch, si, sp = np.array([0, 1]), np.zeros(2, np.int64), np.zeros(2, np.int64)
    prev, tar, u = np.zeros(2, np.int64), np.array([q["phi_h_off_SP"]]), np.zeros(16)
    C.stimulation(p, h, head, C.Phases(touch, si, sp, prev, tar), C.Delays(4, 2, 1), u)
    assert tar[0] == pytest.approx(q["phi_h_off_SP"] - q["c_d"] * 0.3 + q["c_v"] * 1.1, abs=1e-15)
    h[0, C.OD] = 0.0
    C.stimulation(p, h, head, C.Phases(touch, si, sp, prev, tar), C.Delays(4, 2, 1), u)   # SP still on: no new target
    assert tar[0] == pytest.approx(q["phi_h_off_SP"] - q["c_d"] * 0.3 + q["c_v"] * 1.1, abs=1e-15)


def test_clip_and_nan():
    u = np.array([-0.5, 0.3, 1.7, np.nan, np.inf, -np.inf])
    C.clip_stimulation(u)
    assert list(u) == [0.0, 0.3, 1.0, 0.0, 1.0, 0.0]


@pytest.mark.parametrize("delays", [(4, 2, 1), (8, 4, 2)])
def test_delays_step_input_arrives_k_steps_later(delays):
    """A step in an observation shows up in the stimulation exactly k control steps later."""
    dl, dm, ds = delays
    H = max(delays) + 1
    p = P.REFERENCE_GAIT.copy()
    h = np.zeros((H, C.NOBS))
    h[:, C.OTK] = h[:, C.LEG + C.OTK] = np.pi     # straight knees
    touch, si, sp, prev = np.array([1, 1]), np.zeros(2, np.int64), np.zeros(2, np.int64), np.zeros(2, np.int64)
    tar, u = np.array([1.0]), np.zeros(16)
    probes = {C.SOL: (C.OF + C.SOL, dl), C.VAS: (C.OF + C.VAS, dm)}
    seen = {}
    head = 0
    base = None
    for step in range(12):
        head = (head + 1) % H
        h[head] = h[(head - 1) % H]
        if step == 3:                              # the step input is recorded at step 3
            h[head, C.OF + C.SOL] = 0.5
            h[head, C.OF + C.VAS] = 0.5
        C.stimulation(p, h, head, C.Phases(touch, si, sp, prev, tar), C.Delays(dl, dm, ds), u)
        if base is None:
            base = u.copy()
        for m, (idx, k) in probes.items():
            if m not in seen and u[m] != base[m]:
                seen[m] = step - 3
    assert seen == {C.SOL: dl, C.VAS: dm}


# ---- energy -----------------------------------------------------------------------------------------

def test_energy_terms():
    assert f_a(0.5, 1.0) == pytest.approx(40 * 0.5 + 133 * 0.5)
    assert f_a(0.5, 0.0) == 0.0
    assert f_m(0.81, 1.0) == pytest.approx(74 * 0.81 + 111 * 0.19)
    assert [g_length(x) for x in (0.3, 0.5, 0.8, 1.0, 1.2, 1.5, 1.6)] == pytest.approx(
        [0.5, 0.5, 0.8, 1.0, 0.6, 0.0, 0.0])
    m = muscle_masses(BODIES["normal"].l0)
    assert m[0] == pytest.approx(math.pi * 0.0364**2 * 0.207927404 * 1016)


def test_metabolic_rate_by_hand():
    l0 = np.tile(BODIES["normal"].l0, 2)
    mass = muscle_masses(l0)
    lam = np.tile([0.50, 0.50, 0.50, 0.81, 0.54, 0.70, 0.44, 0.423], 2)
    fmax = np.tile([2000.0, 1500, 6000, 4000, 1500, 800, 3000, 1000], 2)
    rng = np.random.default_rng(5)
    u = rng.uniform(0, 1, 16)
    force = -rng.uniform(0, 1, 16) * fmax           # MuJoCo's muscle forces are negative
    length = l0 * rng.uniform(0.6, 1.4, 16)
    vel = rng.normal(0, 0.3, 16)
    rates = np.zeros(16)
    got = metabolic_rate(u, MuscleSensors(force, length, vel), MuscleConstants(fmax, l0, mass, lam), 80.0, rates)
    A = sum(mass[i] * (40 * lam[i] * math.sin(math.pi * u[i] / 2)
                       + 133 * (1 - lam[i]) * (1 - math.cos(math.pi * u[i] / 2))) for i in range(16))
    a = np.abs(force) / fmax
    M = sum(mass[i] * g_length(length[i] / l0[i]) * (74 * lam[i] * math.sin(math.pi * a[i] / 2)
                                                      + 111 * (1 - lam[i]) * (1 - math.cos(math.pi * a[i] / 2)))
            for i in range(16))
    W = 1.25 * abs(sum(abs(force[i]) * min(vel[i], 0) for i in range(16)))
    assert got == pytest.approx(A + M + W + 1.51 * 80, rel=1e-12)
    assert rates.sum() == pytest.approx(A + M + W, rel=1e-12)


# ---- trial ------------------------------------------------------------------------------------------

def test_reference_gait_matches_the_published_model():
    r = evaluate(P.REFERENCE_GAIT, 1.25)
    assert r.walked and r.steps == 5000 and r.fell_reason is None
    assert r.distance == pytest.approx(29.98, rel=0.005)
    assert r.speed == pytest.approx(1.199, rel=0.005)
    assert r.cot == pytest.approx(0.4648, rel=0.005)


def test_start_mean_walks():
    r = evaluate(P.START_MEAN, 1.25)
    assert r.walked
    assert r.distance == pytest.approx(30.2, rel=0.01)
    assert r.cot == pytest.approx(0.475, rel=0.01)


@pytest.mark.slow
def test_reference_gait_walks_with_noise_for_five_seeds():
    rs = [evaluate(P.REFERENCE_GAIT, 1.25, noise_seed=s) for s in range(5)]
    assert all(r.walked for r in rs), [r.fell_reason for r in rs]
    assert len({r.distance for r in rs}) == 5


def test_same_seed_same_result_other_seed_other_trajectory():
    a = evaluate(P.START_MEAN, 1.3, noise_seed=11)
    b = evaluate(P.START_MEAN, 1.3, noise_seed=11)
    c = evaluate(P.START_MEAN, 1.3, noise_seed=12)
    assert a == b                                   # bit-identical floats
    assert a.distance != c.distance and a.cot != c.cot
    assert evaluate(P.START_MEAN, 1.3) == evaluate(P.START_MEAN, 1.3)


def test_cost_and_cot_recomputed_step_by_step():
    """f and CoT of evaluate() against the formulas of docs/objective.md, stepped from Python."""
    setup = Setup(T=400)
    r = evaluate(P.REFERENCE_GAIT, 1.1, setup=setup)
    w = walker_for(setup.body, setup.delays)
    w.reset(P.REFERENCE_GAIT)
    cost = energy = 0.0
    for t in range(setup.T):
        rate, fall = w.step(P.REFERENCE_GAIT)
        assert fall is None
        energy += rate * 0.005
        vx, th = w.data.qvel[0], w.data.qpos[2]
        cost += -1 + 1.0 * th**2 + min(1.0, 5.0 * (vx - 1.1) ** 2)
    cot = energy / (abs(w.x) * 9.8 * 80)
    assert r.cot == pytest.approx(cot, rel=1e-12)
    assert r.cost == pytest.approx(cost + 5000 * (cot - 0.3), rel=1e-12)
    assert r.energy == pytest.approx(energy, rel=1e-12)


def test_falls_are_penalised_and_capped():
    lazy = evaluate(np.zeros(P.N) + P.BOUNDS[:, 0], 1.25)   # all stimulations zero: collapses
    assert not lazy.walked and lazy.fell_reason in ("contact", "pelvis_low")
    # the 5000 fall penalty (fell before step 702) plus the end term, and per step c_t in [-1, 2]
    end = 5000 + 5000 * (lazy.cot - 0.3)
    assert lazy.steps < 702 and end - lazy.steps < lazy.cost < end + 2 * lazy.steps
    capped = evaluate(np.zeros(P.N) + P.BOUNDS[:, 0], 1.25, setup=Setup(alpha_c=1e6, cot_offset=0.0))
    assert capped.cost == 10000.0


@pytest.mark.parametrize("bad, match", [
    (np.zeros(55), "56 values"),
    (np.full(56, np.nan), "non-finite"),
    (np.r_[P.REFERENCE_GAIT[:-1], np.inf], "c_v"),
])
def test_bad_params_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        evaluate(bad, 1.25)


@pytest.mark.parametrize("speed", [-0.1, float("nan"), "fast"])
def test_bad_speed_is_refused(speed):
    with pytest.raises(ValueError, match="v_tar"):
        evaluate(P.REFERENCE_GAIT, speed)


def test_bad_setup_is_refused():
    with pytest.raises(ValueError, match="unknown setup"):
        Setup.named("moon")
    with pytest.raises(ValueError, match="unknown body"):
        Setup(body="giant")
    with pytest.raises(ValueError, match="alpha_c"):
        Setup(alpha_c=-1)
    assert Setup.double_delay().delays == (8, 4, 2)
    assert Setup.other_cost().alpha_t == 0 and Setup.other_cost().alpha_c == 2500
    assert Setup.short_body().body == "short"


def test_unstable_simulation_ends_as_a_fall():
    """MuJoCo resets the data on a bad state and only warns: the trial must end, not go on."""
    s = Setup()
    w = walker_for(s.body, s.delays)
    w.reset(P.REFERENCE_GAIT)
    w.data.qvel[3] = 1e12                      # beyond MuJoCo's mjMAXVAL: flagged as unstable
    steps, fall, energy, cost, sum_vx, x = run_trial(
        w.sim, P.REFERENCE_GAIT.copy(), 1.25, TrialTerms(100, 1.0, 5.0, 5000.0, 702, 700, 0.05),
        Noise(np.zeros((0, 16)), 1000))
    assert fall == 3 and steps == 1
    w.reset(P.REFERENCE_GAIT)                       # a reset walker walks again
    assert w.step(P.REFERENCE_GAIT)[1] is None


def test_noise_first_changes_a_stimulation_at_step_1001():
    """docs/controller.md: noise from control step j = 1001 (0-based; the published code tests j > 1000)."""
    assert Setup().noise_start == 1001
    quiet = evaluate(P.REFERENCE_GAIT, 1.25, setup=Setup(T=1001))
    noisy = evaluate(P.REFERENCE_GAIT, 1.25, setup=Setup(T=1001), noise_seed=5)
    assert noisy == quiet                           # steps 0 … 1000 carry no noise: the same bits
    quiet = evaluate(P.REFERENCE_GAIT, 1.25, setup=Setup(T=1002))
    noisy = evaluate(P.REFERENCE_GAIT, 1.25, setup=Setup(T=1002), noise_seed=5)
    assert noisy.energy != quiet.energy             # step 1001's stimulations are noisy


def test_stop_rule_at_step_701_on_the_previous_700_speeds():
    """docs/objective.md: at step j >= 701, after the step and before its v_x is recorded, stop if
    |mean of v_x of steps j-700 … j-1| < stop_speed; the stopping step's cost counts."""
    w = walker_for(Setup().body, Setup().delays)
    w.reset(P.REFERENCE_GAIT)
    vx, cost = [], 0.0
    for t in range(703):
        w.step(P.REFERENCE_GAIT)
        v, th = w.data.qvel[0], w.data.qpos[2]
        vx.append(v)
        cost += -1 + th**2 + min(1.0, 5.0 * (v - 1.25) ** 2)
        if t == 701:
            cost_701, x_701 = cost, w.x
    m701 = abs(np.mean(vx[1:701]))                  # the window the test at j = 701 sees
    assert abs(m701 - abs(np.mean(vx[2:702]))) > 1e-6 and abs(m701 - abs(np.mean(vx[0:700]))) > 1e-6
    stop = evaluate(P.REFERENCE_GAIT, 1.25, setup=Setup(stop_speed=m701 + 1e-9))
    assert stop.fell_reason == "stopped" and not stop.walked and stop.steps == 702   # stopped at j = 701
    assert stop.distance == x_701
    cot = stop.energy / (abs(x_701) * 9.8 * 80)
    assert stop.cost == pytest.approx(cost_701 + 5000 * (cot - 0.3), rel=1e-12)
    later = evaluate(P.REFERENCE_GAIT, 1.25, setup=Setup(stop_speed=m701 - 1e-9, T=703))
    assert later.steps != 702                                # just above the speed: no stop at j = 701
    assert not stopped(700, 0.0, 700, 0.05) and stopped(701, 0.0, 700, 0.05)
    assert not stopped(701, -700 * 1.0, 700, 0.05)          # walking backwards is not standing still
