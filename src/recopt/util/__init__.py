"""Helpers every layer may use, knowing nothing of parachutes and importing nothing of recopt.

:mod:`.finite`: numbers in verdicts and messages are finite or refused; :mod:`.labels`:
labels from the user shown on one line and shortened; :mod:`.progress`: progress bars on
stderr for long runs (tqdm, loaded when a bar is drawn); :mod:`.lazy`: a package's public
names loaded on first use (PEP 562); :mod:`.buildcache`: built CasADi Functions kept on
disk between command-line runs; :mod:`.native`: CasADi Functions compiled to C by the
system's compiler once they are called often. Import them from their modules.
"""
