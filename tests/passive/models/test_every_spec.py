"""One test run against every shipped spec: what any walker must satisfy, whichever it is.

* the spec says what it is: a description, a meaning for every coordinate and parameter, units,
  defaults inside their ranges, a value outside them refused by name;
* a walker is plain data: equal walkers from equal specs and values, pickled as its spec's text and
  its values, its parameters by name (``walker.params.NAME``, ``with_params``);
* at its gait on the reference slope (found without a guess): ``T + V`` constant within each phase
  of the step (scipy, dense output), the step ending on the Poincare section, and the cost of
  transport equal to ``sin(slope)`` (a passive gait loses at its impacts what it gains downhill);
* heel strike conserves the whole walker's angular momentum about the new contact point and does
  not add kinetic energy, from perturbed states too. The momentum is computed here from the spec's
  masses, inertias and the drawn positions (velocities by central differences), not from the
  derived impact equations.
"""

import math
import pickle

import numpy as np
import pytest
import sympy as sp

from bipedlab.errors import ParameterError
from bipedlab.passive.analysis import find_gait
from bipedlab.passive.analysis.basins import parse_plane
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models import MODELS, load_model, parse_spec


@pytest.fixture(scope="module", params=MODELS)
def walker(request):
    return load_model(request.param)


@pytest.fixture(scope="module")
def gait(walker):
    return find_gait(walker, walker.reference_slope)


def test_the_spec_says_what_everything_is(walker):
    s = walker.spec
    assert walker.description and walker.name == s.name
    assert all(s.coordinate_docs) and len(s.coordinate_docs) == walker.n_q
    for p in walker.params.declared:
        assert p.doc and p.check(p.default) == p.default
        assert walker.params[p.name] == p.default == getattr(walker.params, p.name)
    lo, hi = walker.slope_range
    assert lo < walker.reference_slope < hi
    walker.describe()  # a listing without errors, its coordinates and parameters named
    parse_plane(walker)  # its basin's default plane is a valid one
    assert [c["name"] for c in walker.describe()["coordinates"]] == list(walker.coordinate_names)


def test_out_of_range_values_are_refused_by_name(walker):
    for p in walker.params.declared:
        bad = (p.high + 1.0) if p.high is not None else (p.low - 1.0)
        with pytest.raises(ParameterError, match=rf"invalid {p.name} = "):
            walker.with_params(**{p.name: bad})
    with pytest.raises(ParameterError, match=f"a parameter of the {walker.name} model"):
        walker.with_params(no_such_parameter=1.0)


def test_a_walker_is_plain_data(walker):
    assert load_model(walker.name) == walker and hash(load_model(walker.name)) == hash(walker)
    assert parse_spec(walker.spec.text) is walker.spec  # one parse per text
    again = pickle.loads(pickle.dumps(walker))
    assert again == walker and again.params.as_dict() == walker.params.as_dict()
    for p in walker.params.declared:  # a changed value is another walker, the others kept
        lo = p.low if p.low is not None else p.default - 1.0
        hi = p.high if p.high is not None else p.default + 1.0
        new = p.default + (1.0 if p.integer else 0.01 * (hi - lo))
        new = new if new <= hi else p.default - (1.0 if p.integer else 0.01 * (hi - lo))
        other = walker.with_params(**{p.name: new})
        assert other != walker and other.params[p.name] == new
        assert other.with_params(**{p.name: p.default}) == walker


def _energy_segments(walker, r):
    """``T + V`` along the step, split after each jump inside it (a lock impact)."""
    tr = r.trajectory
    E = np.array([sum(walker.energy(x)) for x in tr.x])
    jumps = {g.name for g in walker.phase_guards()[:-1] if g.jump is not None}
    cuts = [np.flatnonzero(tr.t == t)[0] + 1 for name, t in tr.events if name in jumps]
    return np.split(E, cuts)


def test_energy_is_conserved_within_each_phase_and_the_cot_is_sin_slope(walker, gait):
    slope = gait.slope
    r = step_map(walker, gait.state, slope, dense=True, backend="scipy")
    assert not r.fell
    for seg in _energy_segments(walker, r):
        assert np.ptp(seg) < 1e-8 * max(1.0, np.abs(seg).max())
    assert walker.on_section(r.x, slope) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(r.x, gait.state, atol=1e-7)
    assert gait.cost_of_transport == pytest.approx(math.sin(slope), rel=1e-7)


def _angular_momentum(walker, x, about):
    """Counter-clockwise angular momentum about the point ``about`` (stance foot frame) of every
    mass and rigid body of the spec: ``sum m (r - P) x v + I w``."""
    s = walker.spec
    n = walker.n_q
    q, qd = x[:n], x[n:]
    values = dict(zip(s.param_symbols, walker.p.tolist()))
    if s.limit is not None:
        values[s.limit] = 0.0
    h = 1e-6
    here = walker.points(x)
    plus, minus = (walker.points(np.concatenate([q + e * h * qd, qd])) for e in (1.0, -1.0))
    total = 0.0
    for name, mass, inertia, angle in [(m.name, m.mass, 0, None) for m in s.masses] + [
        (b.name, b.mass, b.inertia, b.angle) for b in s.bodies
    ]:
        m = float(sp.sympify(mass).xreplace(values))
        d = here[name] - about
        v = (plus[name] - minus[name]) / (2 * h)
        total += m * (d[0] * v[1] - d[1] * v[0])
        if angle is not None:  # angles are clockwise: the counter-clockwise rate is -d(angle)/dt
            rate = sum(sp.diff(angle, c) * w for c, w in zip(s.q, qd))
            total -= float(sp.sympify(inertia).xreplace(values)) * float(rate.xreplace(values))
    return total


def test_heel_strike_conserves_angular_momentum_about_the_new_contact(walker, gait):
    rng = np.random.default_rng(7)
    slope = gait.slope
    checked = 0
    for k in range(4):
        x0 = gait.state + (0.0 if k == 0 else 1e-3) * rng.standard_normal(walker.n_x)
        x0 = walker.from_section(walker.to_section(x0, slope), slope)
        r = step_map(walker, x0, slope, backend="scipy")
        if r.fell:
            continue
        contact = walker.swing_foot(r.x_minus)
        before = _angular_momentum(walker, r.x_minus, contact)
        after = _angular_momentum(walker, r.x, np.zeros(2))  # the new stance foot: the origin
        assert after == pytest.approx(before, rel=1e-7, abs=1e-9)
        assert walker.energy(r.x)[0] <= walker.energy(r.x_minus)[0] * (1 + 1e-12)
        checked += 1
    assert checked >= 2
