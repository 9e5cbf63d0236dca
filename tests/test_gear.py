# SPDX-License-Identifier: GPL-2.0-or-later
"""Gear's 4-value predictor-corrector ``fix gear/sphere`` (issue 3, acceptance point 1).

Units and set-up
----------------
Equal disks, ``d = 1``, ``m = 1`` (``set density/disc 4/pi``), ``kn = 1e5``,
``kt = kn/2``.  The time steps of the issue are ``dt = tau_c / N`` with the
paper's (§3.3) ``tau_c = sqrt(m (pi^2 + ln^2 e) / (4 kn))``, ``m = 1``; the
actual duration of a collision of two equal disks is
``t_c = sqrt(m_ij (pi^2 + ln^2 e) / kn) = sqrt(2) tau_c`` (``m_ij = 1/2``),
i.e. ``sqrt(2) N`` steps.  Several independent pairs of disks share one box
(3 diameters apart, they never meet): every integrator in LAMMPS is per atom
and each disk has at most one contact, so each pair evolves exactly as it
would alone, and one run measures all the phases (below) at once.

1. Damped head-on collision (``e = 0.1``, ``mu = 0``, ``cohesion none``)
------------------------------------------------------------------------
The linear spring-dashpot gives a restitution of the normal relative velocity
of exactly ``e`` (see ``test_collision.py``); the error is
``e_meas / e - 1``, ``e_meas = -v_out / v_in`` from the ballistic relative
velocities before and after the contact.  The phase of the contact onset
relative to the time grid is set by the initial gap
``(4 + (k + 1/2)/8) v0 dt``, k = 0..7.

The viscous force ``zeta hdot`` does not vanish at ``h = 0``: the force jumps
from 0 to ``zeta v0`` at the onset and from ``~ -zeta e v0`` (attractive) to 0
at the end.  A law sampled once per step (``pair_style cohesive substep no``,
the paper's, and the only one of plugin builds older than the sub-step
keyword) applies the force of the last step with ``h > 0`` over a whole step
or not at all: an impulse ``~ zeta e v0 dt``, a fraction ``~ zeta dt / m_ij``
(6.6 % at ``tau_c/50``) of the outgoing momentum ``m_ij e v0``.  As a function
of the phase the error is then a step function (it jumps when one step more
or less falls inside the contact, and hardly varies otherwise) whose jump,
``max - min`` over the phases, is ``~ zeta dt / m_ij`` for any integrator; with
Gear at ``tau_c/50`` it is -1.9 % or +4.7 %, which no step-sampled scheme could
bring within 1 % for every phase (that needs a jump below 2 %).  The
sub-step contact time (``substep yes``) weights the force of the steps in
which a contact begins or ends by the fraction of the step in contact, which
removes that O(dt) term:
measured with Gear, 0.03 % to 0.09 % at ``tau_c/50``, decreasing about as
dt^2; velocity Verlet stays near -5.7 % at ``tau_c/50`` (O(dt): it evaluates
the dashpot with the half-step velocity).  A Python transcription of the
Gear recurrence (textbook Nordsieck form, forces at the predicted positions
and velocities, either law) reproduces the LAMMPS errors to 1e-12, so these
numbers are the algorithm's, not a slip in the C++.

Assertions (as issue 3 states them, not loosened), with ``pair_style
cohesive substep yes`` (the default is the paper's ``substep no`` since
chart 6 of docs/benchmarks.md; these tests are about the sub-step model): at ``dt = tau_c/50`` the Gear error is below 1 % for *every* onset
phase (a collision in a flow has an arbitrary phase, so a criterion met for
one lucky gap only would mean nothing), and the error envelope
``max_phase |e_meas/e - 1|`` decreases from ``tau_c/50`` to ``tau_c/100`` to
``tau_c/200``.  Printed (``pytest -s``): the errors of gear/sphere and
nve/sphere (velocity Verlet) at ``tau_c/20, /50, /100, /200`` for every phase,
with ``substep yes`` and, if the plugin has the keyword, with
``substep no``.

2. Elastic collision (``e = 1``, ``mu = 0``, ``nc = 0``)
------------------------------------------------------
Kinetic energy after / before (in the centre-of-mass frame, the total) must
be 1 within ``1e-4`` (relative) at ``tau_c/50`` with gear/sphere, again for
every onset phase.  The force ``kn h`` is continuous but has a kink at the
onset and at the end of the contact.  The part of the first and last steps
spent in contact is not resolved by a step-sampled law (an O((omega dt)^2)
error on each side, ``omega = sqrt(kn/m_ij)``, which only partly cancels), and
``substep yes`` does not resolve it either: it multiplies ``kn h`` at the
step by the fraction ``phi`` in contact, whereas the elastic impulse of a
partial step is ``kn |hdot| (phi dt)^2 / 2`` (the overlap grows from 0 within
the step).  Measured with Gear at ``tau_c/50``: up to 3.8e-4 (step-sampled) and
4.4e-4 (``substep yes``), the same as velocity Verlet to two digits: this
error is the force law's sampling, not the integrator's.

3. Order of convergence away from contact onset
-----------------------------------------------
Two disks in permanent contact, undamped (``e = 1``, ``mu = 0``).  With
``nc = 0`` the only force is ``kn h``, whose equilibrium is ``h = 0``: an
oscillation of ``h`` between ``A`` and ``3A`` is impossible, the contact
would open at each period (back to the onset problem).  The pair therefore
uses cohesion ``dmt`` (constant attraction ``-Nc`` for ``h > 0``, no velocity
dependence) with ``Nc = 2 A kn``: the force ``kn h - Nc`` vanishes at
``h = 2A`` and is linear in ``h``, so ``m_ij x'' = -kn x`` for ``x = h - 2A``,
``omega = sqrt(kn/m_ij)``, ``T = 2 pi / omega``.  Started at rest at the
turning point ``h = 3A`` (``A = 0.01``), ``h(t) = 2A + A cos(omega t)`` stays
in ``[A, 3A]`` (asserted: the contact never opens).

The run lasts ``(M + 1/4) T`` (``M = 5``) with ``dt = T/N``, N = 40, 80, 160,
320, and ends at a zero crossing of ``h - 2A``, where ``h`` is most sensitive to
the phase error: the measured error is ``|h(t_end) - 2A| / A``.  Asserted: the
slope of ``log(error)`` vs ``log(dt)`` equals the global order of the
integrator within +-0.3:

* velocity Verlet: 2.
* Gear 4-value, coefficients (1/6, 5/6, 1, 1/3): **4** for positions, not 3.
  One step from the exact values (x, v, a, b) of a smooth trajectory: the
  cubic predictor misses ``-x4 dt^4/24`` in the position and ``-x4 dt^2/2`` in
  the acceleration (``x4`` the fourth derivative), so the corrector sees
  ``f/m - a_p = x4 dt^2/2 + O(dt^4)`` and adds ``c0 (dt^2/2) x4 dt^2/2`` to the
  position: with ``c0 = 1/6`` the ``dt^4`` terms cancel, the one-step position
  error is O(dt^5) and the global one O(dt^4).  The eigen-analysis of the
  one-step matrix on ``x'' = -omega^2 x`` agrees: the principal root is
  ``exp(i omega dt)`` with a phase error ``~ 0.04 (omega dt)^5`` and a modulus
  error ``O((omega dt)^6)`` per step, the two parasitic roots have modulus
  ``~ 0.3 omega dt`` (strongly damped).  The "order three" of the paper counts
  the derivatives kept (up to the third, ``b``), not the convergence order.
  The velocity component of the principal eigenvector differs from
  ``i omega x`` by O((omega dt)^3), a bounded (not accumulating) deviation, so
  Gear's *velocities* are only O(dt^3): printed as ``v_whole``, the velocity
  error at whole periods (a zero of ``hdot``), whose local slope falls from
  3.7 towards 3 over N = 40..320.
  The start at a turning point matters: ``fix gear/sphere`` starts an atom
  from ``a = f/m`` and ``b = 0`` (setup); the exact ``b = d(f/m)/dt = -kn
  hdot / m`` vanishes at ``hdot = 0`` only.  A second pair started at
  ``h = 2A`` with ``hdot = A omega`` (the issue's example) is measured too and
  printed: its ``h`` at whole periods (where the start error does not show,
  ``sin = 0``) converges as O(dt^4), but its full state error (``|dh|`` and
  ``|dhdot|/omega``) only as O(dt^2): the inconsistent ``b = 0`` start costs
  an O(dt^2) velocity offset that is never corrected.  A third, damped pair
  (``e = 0.9``, velocity-dependent force, started with the consistent ``b =
  0``) is printed for information: Gear evaluates the dashpot with the
  predicted velocity and Verlet with the half-step velocity, which lowers
  both orders (measured: about 3.2 and 1.1).

Rotation: a single disk carrying a point dipole (``atom_style hybrid sphere
dipole``) in a uniform field (``fix efield``) feels the constant torque
``tau = mu x E`` and no force (charge 0, uniform field); ``fix gear/sphere``
does not rotate the dipole, so the torque stays constant and
``omega(t) = (tau / I) t`` with ``I = m r^2 / 2`` must hold up to round-off
(Gear is exact for a constant acceleration once ``alpha = tau/I``):
``1e-12`` relative.  (``fix addtorque`` would not do: it applies a rigid-body
torque to a group through forces about its centre of mass, which vanish for a
single disk.)  The gear fix is defined *after* ``fix efield`` because its
setup takes ``alpha`` from the torques present when it runs; the reverse order
is printed for information.

4. Restart of the Gear derivatives
----------------------------------
An oblique, frictional, cohesive contact (``e = 0.1``, ``mu = 0.4``,
``nc = 1``, ``dt = tau_c/50``, impact parameter 0.3, approach speed 0.2, spins
2 and -1: the disks stick and roll) forms at step ~60 and holds from step 100
to step 200 (asserted), so all six derivatives are non-zero.  Three ways to
reach step 200: (a) ``run 100`` + ``write_restart``, then ``read_restart`` in a new
process + ``run 100``; (b) ``run 100`` + ``run 100`` in one process; (c) one
``run 200``.  Every LAMMPS ``run`` starts with a setup force evaluation; with
Gear the setup forces do not enter the trajectory (the derivatives of
``primed`` atoms are kept, or read from the restart file, and the setup does
not advance the contact history), so (a) = (b) = (c).  Positions,
velocities, ``omega`` and ``f_ID[1..6]`` (ax ay bx by alpha beta) must agree
at every step 100..200 to 1e-10 relative (to the largest magnitude of each
quantity) between (a) and (b), and to 1e-12 between (b) and (c) (measured:
bitwise equal).  Control: the same split with a gear fix of another ID, which
gets no restart data and restarts from ``a = f/m, b = 0``, must differ by more
than ``1e3 x 1e-10`` in the velocities, or the test could not see a restart
that loses the derivatives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DECK_2D, read_dump_frames, run_lammps

KN = 1.0e5
KT = 0.5 * KN
RHO = 4.0 / math.pi          # areal density: m = rho pi r^2 = 1 for d = 1
M_IJ = 0.5                   # reduced mass of two unit masses
V0 = 1.0                     # approach speed of the collisions
NPHASES = 8                  # onset phases (k + 1/2)/8 of a step
GAP_STEPS = 4                # whole steps of free flight before the onset

FIXES = {"gear": "fix             int all gear/sphere",
         "verlet": "fix             int all nve/sphere disc"}

RESTITUTION_TOL = 1e-2       # issue 3: below 1 % at tau_c/50
ENERGY_TOL = 1e-4            # issue 3: elastic collision, relative
ORDER_TOL = 0.3              # slope of log(error) vs log(dt)
OMEGA_TOL = 1e-12            # constant torque, relative
RESTART_TOL = 1e-10          # restart split vs run 100 + run 100
STRAIGHT_TOL = 1e-12         # run 100 + run 100 vs run 200


def tau_c(e: float) -> float:
    """The paper's tau_c (§3.3) with m = 1: the issue's time steps are tau_c/N."""
    return math.sqrt((math.pi ** 2 + math.log(e) ** 2) / (4.0 * KN))


def zeta(e: float, m_ij: float = M_IJ) -> float:
    """Damping coefficient of pair style cohesive (paper §3.2)."""
    return math.sqrt(m_ij * KN) * (-2.0 * math.log(e)) / math.sqrt(math.pi ** 2
                                                                  + math.log(e) ** 2)


def pairs_deck(pairs, fix: str, dt: float, nsteps: int, coeffs: str, every: int = 1,
               ntypes: int = 1, pair_style: str = "cohesive substep yes") -> str:
    """Deck with independent head-on pairs along x, pair k at y = 3k.

    ``pairs``: (centre distance, relative velocity v2 - v1 along x, type);
    atoms 2k+1 (left) and 2k+2 (right), centre of mass at rest.
    """
    atoms, vels = [], []
    for k, (sep, vrel, atype) in enumerate(pairs):
        atoms.append(f"create_atoms    {atype} single {-0.5 * sep!r} {3.0 * k} 0.0\n"
                     f"create_atoms    {atype} single {0.5 * sep!r} {3.0 * k} 0.0\n")
        vels.append(f"set             atom {2 * k + 1} vx {-0.5 * vrel!r}\n"
                    f"set             atom {2 * k + 2} vx {0.5 * vrel!r}\n")
    return DECK_2D + f"""region          box block -4 4 -2 {3 * len(pairs)} -0.5 0.5
create_box      {ntypes} box
{''.join(atoms)}set             group all diameter 1.0
set             group all density/disc {RHO!r}
velocity        all set 0.0 0.0 0.0
{''.join(vels)}
pair_style      {pair_style}
{coeffs}
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
{fix}
fix             flat all enforce2d
timestep        {dt!r}
thermo          100000
print           "MASS $(mass[1]:%.17g)"
dump            d all custom {every} traj.dump id x y vx vy
dump_modify     d sort id format float %.17g
run             {nsteps}
"""


def _columns(frames, name):
    """(frames, atoms) array of one dumped column."""
    return np.array([f[name] for f in frames])


# ---------------------------------------------------------------------------
# 1 and 2: collisions


def collide(workdir, integrator: str, e: float, n: int, pair_style: str = "cohesive substep yes") -> dict:
    """NPHASES head-on collisions at dt = tau_c(e)/n; errors per phase."""
    dt = tau_c(e) / n
    t_c = math.sqrt(M_IJ * (math.pi ** 2 + math.log(e) ** 2) / KN)
    gaps = [(GAP_STEPS + (k + 0.5) / NPHASES) * V0 * dt for k in range(NPHASES)]
    nsteps = GAP_STEPS + 1 + math.ceil(t_c / dt) + 10
    coeffs = f"pair_coeff      * * kn {KN} kt {KT} e {e} mu 0.0 nc 0.0 cohesion none"
    run = run_lammps(pairs_deck([(1.0 + g, -V0, 1) for g in gaps], FIXES[integrator], dt,
                                nsteps, coeffs, pair_style=pair_style), workdir)
    assert run.printed("MASS")[0][0] == pytest.approx(1.0, rel=1e-12)
    frames = read_dump_frames(workdir / "traj.dump")
    assert len(frames) == nsteps + 1
    x, vx, vy = (_columns(frames, c) for c in ("x", "vx", "vy"))
    e_err, ke_err = [], []
    for k in range(NPHASES):
        i1, i2 = 2 * k, 2 * k + 1
        h = 1.0 - (x[:, i2] - x[:, i1])
        vrel = vx[:, i2] - vx[:, i1]
        touching = np.flatnonzero(h > 0.0)
        assert touching.size > 0, "no contact"
        assert touching.size == touching[-1] - touching[0] + 1, "contact reopened"
        assert touching[-1] < len(h) - 4, "run too short: contact not over"
        assert vrel[0] == pytest.approx(-V0, rel=1e-12)
        # ballistic after the contact (Gear's derivatives settle within 2 steps)
        assert np.ptp(vrel[-3:]) <= 1e-12 * V0
        e_err.append(-vrel[-1] / vrel[0] / e - 1.0)
        ke = (vx[:, [i1, i2]] ** 2 + vy[:, [i1, i2]] ** 2).sum(axis=1)
        ke_err.append(ke[-1] / ke[0] - 1.0)
    return {"e_err": np.array(e_err), "ke_err": np.array(ke_err), "dt": dt}


@pytest.fixture(scope="module")
def collisions(tmp_path_factory):
    """Restitution (e = 0.1) and energy (e = 1) errors over the onset phases."""
    work = tmp_path_factory.mktemp("collisions")
    res = {}
    for integrator in ("gear", "verlet"):
        for n in (20, 50, 100, 200):
            res[integrator, 0.1, n] = collide(work / f"{integrator}_e0.1_N{n}",
                                              integrator, 0.1, n)
        res[integrator, 1.0, 50] = collide(work / f"{integrator}_e1_N50", integrator, 1.0, 50)
    _print_restitution("pair_style cohesive substep yes", res)

    # for information: the step-sampled law of the paper (substep no), if this
    # build of the plugin has the keyword
    probe = run_lammps(DECK_2D + "region box block -1 1 -1 1 -0.5 0.5\ncreate_box 1 box\n"
                       f"pair_style {STEP_SAMPLED}\n", work / "probe", check=False)
    if probe.returncode == 0:
        sampled = {}
        for integrator in ("gear", "verlet"):
            for n in (20, 50, 100, 200):
                sampled[integrator, 0.1, n] = collide(
                    work / f"sampled_{integrator}_e0.1_N{n}", integrator, 0.1, n, STEP_SAMPLED)
            sampled[integrator, 1.0, 50] = collide(work / f"sampled_{integrator}_e1_N50",
                                                   integrator, 1.0, 50, STEP_SAMPLED)
        _print_restitution(f"pair_style {STEP_SAMPLED}", sampled)
        for integrator in ("gear", "verlet"):
            ke = sampled[integrator, 1.0, 50]["ke_err"]
            print(f"  {integrator:6s} e = 1, tau_c/50: KE after/before - 1 in "
                  f"[{ke.min():+.2e}, {ke.max():+.2e}]")
    else:
        print(f"(this plugin build has no 'pair_style {STEP_SAMPLED}': "
              "the default is the step-sampled law)")
    return res


STEP_SAMPLED = "cohesive substep no"


def _print_restitution(title, res):
    print(f"\n{title}: restitution error e_meas/e - 1 (e = 0.1) over the onset phases "
          f"(k+1/2)/{NPHASES}:")
    for integrator in ("gear", "verlet"):
        for n in (20, 50, 100, 200):
            err = res[integrator, 0.1, n]["e_err"]
            print(f"  {integrator:6s} tau_c/{n:<3d}: min {100 * err.min():+7.3f} %  "
                  f"max {100 * err.max():+7.3f} %  envelope {100 * np.abs(err).max():6.3f} %  "
                  f"[{' '.join(f'{100 * v:+.3f}' for v in err)}]")


def test_gear_restitution_below_1pct_at_tau50(collisions):
    """Issue 3: Gear, e = 0.1 head-on collision, |e_meas/e - 1| < 1 % at tau_c/50 for
    every onset phase (fails with a step-sampled law: -1.9 % or +4.7 %; the sub-step
    contact time of pair cohesive gives 0.03 % to 0.09 %)."""
    err = collisions["gear", 0.1, 50]["e_err"]
    verlet = collisions["verlet", 0.1, 50]["e_err"]
    print(f"\ngear tau_c/50: {100 * err.min():+.2f} % .. {100 * err.max():+.2f} %; "
          f"verlet: {100 * verlet.min():+.2f} % .. {100 * verlet.max():+.2f} %")
    assert np.abs(err).max() < RESTITUTION_TOL, err


def test_gear_restitution_error_decreases_with_dt(collisions):
    """Envelope max_phase |e_meas/e - 1| of Gear decreases tau_c/50 -> /100 -> /200."""
    env = {n: np.abs(collisions["gear", 0.1, n]["e_err"]).max() for n in (50, 100, 200)}
    spread = {n: np.ptp(collisions["gear", 0.1, n]["e_err"]) for n in (50, 100, 200)}
    print("\ngear envelope: " + ", ".join(f"tau_c/{n}: {100 * v:.2f} %" for n, v in env.items())
          + "; max-min over phases: "
          + ", ".join(f"tau_c/{n}: {100 * v:.2f} %" for n, v in spread.items()))
    assert env[50] > env[100] > env[200], env


def test_gear_elastic_collision_conserves_energy(collisions):
    """e = 1: kinetic energy after/before = 1 within 1e-4 at tau_c/50 for every onset
    phase (measured up to 3.8e-4 step-sampled, 4.4e-4 with substep yes: the unresolved
    elastic impulse of the partial first and last steps, the same for Verlet)."""
    gear = collisions["gear", 1.0, 50]["ke_err"]
    verlet = collisions["verlet", 1.0, 50]["ke_err"]
    print(f"\nKE after/before - 1 at tau_c/50 over the phases:\n"
          f"  gear   [{' '.join(f'{v:+.2e}' for v in gear)}] max |.| {np.abs(gear).max():.2e}\n"
          f"  verlet [{' '.join(f'{v:+.2e}' for v in verlet)}] max |.| {np.abs(verlet).max():.2e}")
    assert np.abs(gear).max() < ENERGY_TOL, gear


# ---------------------------------------------------------------------------
# 3: convergence order in permanent contact, and rotation

A_OSC = 0.01                 # oscillation amplitude of the overlap
M_PERIODS = 5
N_OSC = (40, 80, 160, 320)   # steps per period (multiples of 4)
E_DAMPED = 0.9
EXPECTED_ORDER = {"gear": 4.0, "verlet": 2.0}


def _oscillator_pairs():
    """(name, x0, v0, gamma, type) of the pairs; x = h - 2A, v = dh/dt."""
    w0 = math.sqrt(KN / M_IJ)
    g = zeta(E_DAMPED) / (2.0 * M_IJ)
    # damped start with d(f/m)/dt = 0, i.e. b = 0 is the exact third derivative
    v_damped = 2.0 * g * w0 ** 2 * A_OSC / (w0 ** 2 - 4.0 * g ** 2)
    return [("turn", A_OSC, 0.0, 0.0, 1), ("mid", 0.0, A_OSC * w0, 0.0, 1),
            ("damped", A_OSC, v_damped, g, 2)]


def _exact(x0, v0, g, t):
    w0 = math.sqrt(KN / M_IJ)
    wd = math.sqrt(w0 ** 2 - g ** 2)
    c, s, d = math.cos(wd * t), math.sin(wd * t), math.exp(-g * t)
    return (d * (x0 * c + (v0 + g * x0) / wd * s),
            d * (v0 * c - (g * v0 + w0 ** 2 * x0) / wd * s))


def oscillate(workdir, integrator: str, n: int) -> dict:
    w0 = math.sqrt(KN / M_IJ)
    period = 2.0 * math.pi / w0
    dt = period / n
    nc = 2.0 * A_OSC * KN    # DMT: static force kn h - Nc vanishes at h = 2A
    coeffs = "\n".join(
        f"pair_coeff      {i} {j} kn {KN} kt {KT} e {e} mu 0.0 nc {nc!r} cohesion dmt"
        for i, j, e in ((1, 1, 1.0), (1, 2, 1.0), (2, 2, E_DAMPED)))
    pairs = _oscillator_pairs()
    deck = pairs_deck([(1.0 - (2.0 * A_OSC + x0), -v0, t) for _, x0, v0, _, t in pairs],
                      FIXES[integrator], dt, M_PERIODS * n + n // 4, coeffs,
                      every=n // 4, ntypes=2)
    run_lammps(deck, workdir)
    frames = read_dump_frames(workdir / "traj.dump")
    assert len(frames) == 4 * M_PERIODS + 2    # every T/4, steps 0 .. (M + 1/4) T
    x, vx = _columns(frames, "x"), _columns(frames, "vx")
    out = {}
    for k, (name, x0, v0, g, _) in enumerate(pairs):
        h = 1.0 - (x[:, 2 * k + 1] - x[:, 2 * k])
        hdot = -(vx[:, 2 * k + 1] - vx[:, 2 * k])
        assert h.min() > 0.0, "the contact opened"
        errs = {}
        for label, frame in (("whole", 4 * M_PERIODS), ("end", 4 * M_PERIODS + 1)):
            t = frames[frame]["step"] * dt
            xe, ve = _exact(x0, v0, g, t)
            dx, dv = h[frame] - 2.0 * A_OSC - xe, hdot[frame] - ve
            errs[f"h_{label}"] = abs(dx) / A_OSC
            errs[f"v_{label}"] = abs(dv) / (A_OSC * w0)
            errs[f"state_{label}"] = math.hypot(dx, dv / w0) / A_OSC
        out[name] = errs
    return out


def _slope(dts, errs):
    return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


@pytest.mark.parametrize("integrator", ["gear", "verlet"])
def test_oscillator_convergence_order(tmp_path, integrator):
    """Permanent contact, smooth force: log(error) vs log(dt) has the slope of the
    integrator's global order (Gear 4, Verlet 2) within +-0.3; error = |h - h_exact|/A
    at t = (M + 1/4) T, a zero crossing of h - 2A, started at the turning point."""
    w0 = math.sqrt(KN / M_IJ)
    dts = np.array([2.0 * math.pi / w0 / n for n in N_OSC])
    res = [oscillate(tmp_path / f"N{n}", integrator, n) for n in N_OSC]

    def series(name, key):
        return np.array([r[name][key] for r in res])

    print(f"\n{integrator}: dt = T/N, N = {N_OSC}")
    for name, key in (("turn", "h_end"), ("turn", "v_end"), ("turn", "v_whole"),
                      ("turn", "state_end"),
                      ("mid", "h_whole"), ("mid", "state_whole"), ("mid", "state_end"),
                      ("damped", "h_end"), ("damped", "state_end")):
        s = series(name, key)
        print(f"  {name:6s} {key:12s} [{' '.join(f'{v:.3e}' for v in s)}] "
              f"slope {_slope(dts, s):.2f}")
    err = series("turn", "h_end")
    slope = _slope(dts, err)
    assert err.max() < 0.1, "not in the asymptotic range"
    assert err.min() > 1e-11, "round-off level: the fit would mean nothing"
    assert abs(slope - EXPECTED_ORDER[integrator]) <= ORDER_TOL, (slope, err)


TORQUE_DECK = """
units           lj
dimension       2
atom_style      hybrid sphere dipole
atom_modify     map array
boundary        p p p
comm_modify     vel yes
region          box block -2 2 -2 2 -0.5 0.5
create_box      1 box
mass            1 1.0
create_atoms    1 single 0.0 0.0 0.0
set             atom 1 diameter 1.0
set             group all density/disc {rho!r}
set             atom 1 dipole 1.0 0.0 0.0
set             atom 1 charge 0.0
pair_style      zero 1.0
pair_coeff      * *
{fixes}
fix             flat all enforce2d
timestep        {dt!r}
dump            d all custom 10 spin.dump id x y vx vy omegaz tqz {extra}
dump_modify     d format float %.17g
run             {nsteps}
"""

E_FIELD = 3.0                # torque tau = mu_x E_y = 3
TORQUE_DT = 1.0e-3
TORQUE_STEPS = 1000


def spin(workdir, fixes: str, extra: str = "") -> dict:
    run_lammps(TORQUE_DECK.format(rho=RHO, fixes=fixes, dt=TORQUE_DT, nsteps=TORQUE_STEPS,
                                  extra=extra), workdir)
    frames = read_dump_frames(workdir / "spin.dump")
    out = {k: np.array([f[k][0] for f in frames]) for k in frames[0] if k not in ("box", "step")}
    out["step"] = np.array([f["step"] for f in frames])
    return out


def test_gear_constant_torque_spins_disk(tmp_path):
    """Constant torque tau on a free disk: omega(t) = tau t / I, I = m r^2/2, exact
    (1e-12 relative) for Gear; alpha = tau/I, beta = 0, no translation."""
    efield = f"fix             e all efield 0.0 {E_FIELD} 0.0"
    inertia = 0.5 * 1.0 * 0.5 ** 2
    alpha = E_FIELD / inertia
    gear = spin(tmp_path / "gear", efield + "\n" + FIXES["gear"], "f_int[5] f_int[6]")
    t = gear["step"] * TORQUE_DT
    exact = alpha * t
    dev = np.max(np.abs(gear["omegaz"] - exact)) / exact[-1]

    # for information: the gear fix defined before the fix that adds the torque,
    # and velocity Verlet
    late = spin(tmp_path / "late", FIXES["gear"] + "\n" + efield, "f_int[5] f_int[6]")
    verlet = spin(tmp_path / "verlet", efield + "\n" + FIXES["verlet"])
    print(f"\nomega(t) vs tau t / I: gear max rel dev {dev:.2e}; "
          f"verlet {np.max(np.abs(verlet['omegaz'] - exact)) / exact[-1]:.2e}; "
          f"gear defined before fix efield: alpha(setup) = {late['f_int[5]'][0]:g} "
          f"(exact {alpha:g}), omega(t_end) - exact = "
          f"{late['omegaz'][-1] - exact[-1]:+.3e} = "
          f"{(late['omegaz'][-1] - exact[-1]) / (alpha * TORQUE_DT):+.3f} alpha dt")

    np.testing.assert_allclose(gear["tqz"], E_FIELD, rtol=1e-14)
    assert dev < OMEGA_TOL
    np.testing.assert_allclose(gear["f_int[5]"], alpha, rtol=1e-14)
    assert np.all(gear["f_int[6]"] == 0.0)
    for key in ("x", "y", "vx", "vy"):
        assert np.all(gear[key] == 0.0), key


# ---------------------------------------------------------------------------
# 4: restart

RESTART_SETUP = DECK_2D + """region          box block -4 4 -4 4 -0.5 0.5
create_box      1 box
create_atoms    1 single {x1!r} -0.15 0.0
create_atoms    1 single {x2!r} 0.15 0.0
set             group all diameter 1.0
set             group all density/disc {rho!r}
velocity        all set 0.0 0.0 0.0
set             atom 1 vx {v1!r} omega 0.0 0.0 2.0
set             atom 2 vx {v2!r} omega 0.0 0.0 -1.0
pair_style      cohesive
pair_coeff      * * kn {kn} kt {kt} e 0.1 mu 0.4 nc 1.0 cohesion sqrt
timestep        {dt!r}
"""

RESTART_COMMON = """neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
comm_modify     vel yes
fix             int all gear/sphere
fix             flat all enforce2d
compute         c all contact/local
thermo_style    custom step c_c
thermo          10
"""


ONSET_STEP = 60              # contact onset, well before the split at step 100
V_STICK = 0.2                # slow enough for the cohesive contact to hold
RESTART_COLUMNS = ("x", "y", "vx", "vy", "omegaz") + tuple(f"f_int[{k}]" for k in range(1, 7))
RESTART_DUMP = f"""dump            d all custom 1 traj.dump id {' '.join(RESTART_COLUMNS)}
dump_modify     d sort id format float %.17g
"""


def _steps_100_to_200(workdir):
    frames = [f for f in read_dump_frames(workdir / "traj.dump") if f["step"] >= 100]
    assert [f["step"] for f in frames] == list(range(100, 201))
    for f in frames:
        assert np.array_equal(f["id"], [1, 2])
    return {c: np.array([f[c] for f in frames]) for c in RESTART_COLUMNS}


def _deviation(a: dict, b: dict) -> dict:
    """Per quantity: max |a - b| / max |a| over steps 100..200 and both atoms."""
    return {c: float(np.max(np.abs(a[c] - b[c])) / np.max(np.abs(a[c]))) for c in RESTART_COLUMNS}


def test_gear_restart_keeps_derivatives(tmp_path):
    """Restart split = run 100 + run 100 (1e-10 rel.) = run 200 (1e-12 rel.) for Gear, at
    every step 100..200: positions, velocities, omega, derivatives ax ay bx by alpha beta."""
    dt = tau_c(0.1) / 50
    # impact parameter 0.3, relative speed V_STICK along x: contact from about step 60
    half = 0.5 * (math.sqrt(1.0 - 0.3 ** 2) + ONSET_STEP * dt * V_STICK)
    setup = RESTART_SETUP.format(rho=RHO, kn=KN, kt=KT, dt=dt, x1=-half, x2=half,
                                 v1=0.5 * V_STICK, v2=-0.5 * V_STICK) + RESTART_COMMON
    contacts = 'print           "CONTACTS $(step) $(c_c)"\n'

    first = run_lammps(setup + "run 100\n" + contacts + "write_restart   split.restart\n",
                       tmp_path / "split1")
    second = run_lammps(DECK_2D + f"read_restart    {tmp_path / 'split1' / 'split.restart'}\n"
                        + RESTART_COMMON + RESTART_DUMP + "run 100\n" + contacts,
                        tmp_path / "split2")
    twice = run_lammps(setup + "run 100\n" + RESTART_DUMP + "run 100\n" + contacts,
                       tmp_path / "twice")
    once = run_lammps(setup + RESTART_DUMP + "run 200\n" + contacts, tmp_path / "once")
    assert first.printed("CONTACTS") == [[100.0, 1.0]], "not in contact at the split"
    for run in (second, twice, once):
        assert run.printed("CONTACTS") == [[200.0, 1.0]], "contact lost before step 200"

    split, two, one = (_steps_100_to_200(r.workdir) for r in (second, twice, once))
    for col in RESTART_COLUMNS[5:]:
        assert np.all(np.abs(two[col][-1]) > 0.0), f"{col} not exercised"
    d_split = _deviation(two, split)
    d_once = _deviation(two, one)
    print("\nrestart split vs run 100 + run 100: "
          + " ".join(f"{c}={v:.1e}" for c, v in d_split.items()))
    print("run 100 + run 100 vs run 200:      "
          + " ".join(f"{c}={v:.1e}" for c, v in d_once.items()))
    assert max(d_split.values()) < RESTART_TOL, d_split
    assert max(d_once.values()) < STRAIGHT_TOL, d_once

    # control: the same split with the derivatives dropped (a gear fix of another
    # ID does not get the restart data and starts from a = f/m, b = 0) must differ,
    # or this test could not see a restart that loses them
    lost = run_lammps(DECK_2D + f"read_restart    {tmp_path / 'split1' / 'split.restart'}\n"
                      + RESTART_COMMON.replace("fix             int all",
                                               "fix             fresh all")
                      + RESTART_DUMP.replace("f_int[", "f_fresh[") + "run 100\n",
                      tmp_path / "lost")
    frames = [f for f in read_dump_frames(lost.workdir / "traj.dump") if f["step"] >= 100]
    dv = max(np.max(np.abs(np.array([f[c] for f in frames]) - two[c])) / np.max(np.abs(two[c]))
             for c in ("vx", "vy", "omegaz"))
    print(f"derivatives dropped at the split: velocity deviation {dv:.1e}")
    assert dv > 1e3 * RESTART_TOL
