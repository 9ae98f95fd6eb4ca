"""What --units si prints, found by following docs/tutorial.md (an SI problem) as written.

The tutorial says "--units si makes every number SI, the sentences included". Each case
here printed a number in the report's units beside SI ones.
"""

from __future__ import annotations

import re

from helpers import cli

PAYLOAD = "docs/examples/payload_si.toml"
REPORT_UNITS = re.compile(r"\b(psf|lbf|ft)\b")


def test_duality_gap_sentence_is_in_the_output_units():
    # the tutorial's envelope question: the certificate's sentence gave the value and the
    # bound as bare numbers in psf ("value 2466.871957, bound 2466.872067") among Pa
    si = cli("optimize", PAYLOAD, "--objective", "q0", "--units", "si")
    report = cli("optimize", PAYLOAD, "--objective", "q0")
    assert si.returncode == report.returncode == 0
    line = next(x for x in si.stdout.splitlines() if "duality gap" in x)
    assert " Pa, bound " in line and not REPORT_UNITS.search(line), line
    line = next(x for x in report.stdout.splitlines() if "duality gap" in x)
    assert " psf, bound " in line, line

