"""The command sweep, mid-hover, through the real GCS link (reliability-notes R2): every supported MAV_CMD x
param slot x {NaN, +-inf, +-1e38, out of range} as COMMAND_LONG and COMMAND_INT, each in a wrong frame and
to a wrong target (sim.app.fuzz.corpus.command_sweep).

Exactly one COMMAND_ACK per command addressed to us, none for another system or component. A bad value is
refused (DENIED, UNSUPPORTED, COMMAND_INT_ONLY / COMMAND_LONG_ONLY, or UNSUPPORTED_MAV_FRAME where
the dialect has it) and changes nothing; only NaN may be ACCEPTED (NaN is
"unchanged / default" in a reserved or optional slot, as PX4's test_mavlink_param_validation has it). After
an accepted command the vehicle is put back into Hold before the next case.
"""

from fc.contracts.mav import mav
from sim.app.fuzz import corpus
from sim.app.fuzz.target import REFUSALS, BatchResult, back_to_hold, changes, send_and_ack, survival_failures

CASES = list(corpus.command_sweep())


def label(case):
    where = f" slot {case.slot} {case.value.name}" if case.slot is not None else ""
    return f"{case.command} {case.encoding.name} {case.fault.name}{where}"


def sweep(t, cases):
    """Every case from the GCS; the violations found (empty: all behaved), and the target at the end."""
    problems = []
    for case in cases:
        before = t.fingerprint()
        results = send_and_ack(t, case.msg, case.command)
        changed = changes(before, t.fingerprint())
        if case.fault is corpus.SweepFault.WRONG_TARGET:
            expected = len(results) == 0 and not changed
        elif len(results) != 1:
            expected = False
        elif results[0] in REFUSALS:
            expected = not changed
        else:
            expected = results[0] == mav.MAV_RESULT_ACCEPTED and case.value is corpus.BadValue.NAN
        if not expected:
            problems.append(f"{label(case)}: acks {results}, changed {[c.split(':')[0] for c in changed]}")
        if changed:
            t = back_to_hold(t)
    return problems, t


def check(hovering, fault):
    cases = [c for c in CASES if c.fault is fault]
    assert cases
    problems, t = sweep(hovering, cases)
    crashes, log = t.crashes, t.crash_log
    if t is not hovering:  # a rebuilt target (the fixture closes its own)
        t.close()
    assert crashes == 0, log
    assert problems == [], f"{len(problems)} of {len(cases)} cases misbehave, e.g. {problems[:12]}"


def test_the_sweep_covers_every_supported_command():
    assert {c.command for c in CASES} == set(corpus.supported_commands())
    assert {c.fault for c in CASES} == set(corpus.SweepFault)


def test_commands_to_another_system_or_component_get_no_ack_and_change_nothing(hovering):
    check(hovering, corpus.SweepFault.WRONG_TARGET)


def test_commands_in_a_wrong_frame_are_refused_once_and_change_nothing(hovering):
    check(hovering, corpus.SweepFault.WRONG_FRAME)


def test_bad_command_values_are_refused_once_and_change_nothing(hovering):
    check(hovering, corpus.SweepFault.VALUE)


def test_the_vehicle_is_unharmed_after_the_wrong_target_sweep(hovering):
    """The sweep's refusals leave the links working (telemetry, answers) and the hover held."""
    res_before = hovering.fingerprint()
    problems, t = sweep(hovering, [c for c in CASES if c.fault is corpus.SweepFault.WRONG_TARGET])
    assert problems == []
    assert t.fingerprint() == res_before
    assert survival_failures(t, BatchResult()) == []
