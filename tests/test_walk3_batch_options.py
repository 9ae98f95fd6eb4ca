"""BatchOptions from Python are checked when made: an unknown objective, free variable,
stage count or time limit used to run the whole batch and fail every case, and units
"imperial" wrote report numbers under a unit system that is not one."""

import pytest

import recopt
from recopt.batch import BatchOptions


@pytest.mark.parametrize("kwargs, match", [
    ({"optimize": "bogus"}, r"^optimize = 'bogus': None \(design only\) or one of altitude"),
    ({"optimize": "q0", "free": ("bogus",)}, r"^free = \('bogus',\): None or a sequence of"),
    ({"optimize": "q0", "free": "alpha"}, r"^free = 'alpha': None or a sequence of"),
    ({"stages": -1}, r"^stages = -1: a whole number from 1 to 200$"),
    ({"stages": 2.5}, r"^stages = 2\.5: a whole number from 1 to 200$"),
    ({"optimize": "q0", "time_limit": -1}, r"^time_limit = -1: None or a number of seconds"),
    ({"optimize": "q0", "time_limit": float("nan")}, r"^time_limit = nan: None or a number"),
    ({"units": "imperial"}, r"^units = 'imperial': 'report' or 'si'$"),
], ids=["objective", "free", "free-str", "stages", "stages-float", "time-limit", "time-nan",
        "units"])
def test_a_bad_option_is_refused_when_made(kwargs, match):
    with pytest.raises(recopt.ProblemError, match=match):
        BatchOptions(**kwargs)


def test_good_options_are_made():
    options = BatchOptions(optimize="q0", free=("alpha", "q0"), stages=3, time_limit=5.0,
                           units="si")
    assert options.stages == 3 and options.units == "si"
