"""``make stress`` prints what the cases measured (tests/stress/common.py: MEASURED)."""

from tests.stress.common import MEASURED, STRESS, STRESS_EXAMPLES


def pytest_terminal_summary(terminalreporter):
    if not MEASURED:
        return
    tr = terminalreporter
    strength = (f"full strength: STRESS=1, {STRESS_EXAMPLES} examples per property"
                if STRESS else "suite strength (make stress for full)")
    tr.write_sep("=", f"stress measurements ({strength})")
    width = max(len(c) for c, _ in MEASURED)
    for case, text in MEASURED:
        tr.write_line(f"{case:<{width}}  {text}")
