"""Every parameter x every bad value of it (sim.app.fuzz.corpus.param_sweep), mid-hover through the GCS link.

A bad PARAM_SET is refused the way PX4 refuses it: one PARAM_VALUE echoing the value still in force, and
nothing the fc holds changes (every parameter, the flight state). A PARAM_SET of an unknown name gets no
PARAM_VALUE and changes nothing.
"""


from fc.contracts.mav import mav
from fc.contracts.param_wire import decode_value, encode_value, f32, param_id_str
from sim.app.fuzz import corpus
from sim.app.fuzz.target import SYSID, BatchResult, HostileTarget, changes, survival_failures

CASES = list(corpus.param_sweep())


def echoes(t, name):
    t.gcs.read()
    return [m for m in t.gcs.inbox if m.get_type() == "PARAM_VALUE" and param_id_str(m.param_id) == name]


def restore(t, name, old):
    """Set the old value back through the GCS link (a new hovering target if that fails)."""
    spec = t.server.params.spec(name)
    t.gcs.send(mav.MAVLink_param_set_message(SYSID, 1, name.encode(), encode_value(spec.kind, old), spec.mav_type),
               t.gcs_addr)
    t.step(3)
    if t.server.params.get(name) == old and t.fc.armed:
        return t
    t.close()
    fresh = HostileTarget()
    fresh.hover()
    return fresh


def same(spec, echoed, old):
    try:
        value = decode_value(spec.kind, echoed.param_value, echoed.param_type)
    except ValueError:
        return False
    return value == old if spec.kind == "int32" else value == f32(old)


def test_the_sweep_covers_every_parameter():
    assert len({c.name for c in CASES if c.bad is not corpus.BadParam.UNKNOWN_NAME}) == len(corpus.PARAMS)


def test_every_bad_parameter_value_is_refused_with_the_old_value(hovering):
    t = hovering
    problems = []
    for case in CASES:
        store = t.server.params
        known = case.bad is not corpus.BadParam.UNKNOWN_NAME
        old = store.get(case.name) if known else None
        before = t.fingerprint()
        t.gcs.clear()
        t.gcs.send(case.msg, t.gcs_addr)
        t.step(2)
        got = echoes(t, case.name)
        changed = changes(before, t.fingerprint())
        if known:
            spec = store.spec(case.name)
            if len(got) != 1 or not same(spec, got[0], old):
                problems.append(f"{case.name} {case.bad.name}: echoes {[m.param_value for m in got]} (old {old})")
        elif got:
            problems.append(f"unknown {case.name!r}: answered {len(got)} PARAM_VALUE")
        if changed:
            problems.append(f"{case.name} {case.bad.name}: changed {[c.split(':')[0] for c in changed]}")
            if known:
                t = restore(t, case.name, old)
    try:
        assert t.crashes == 0, t.crash_log
        assert problems == [], f"{len(problems)} problems in {len(CASES)} cases, e.g. {problems[:12]}"
        assert survival_failures(t, BatchResult()) == []
    finally:
        if t is not hovering:  # a rebuilt target (the fixture closes its own)
            t.close()
