"""The bevtarget web app (Streamlit): the six stages of the thesis procedure as a guided flow.

Start it with ``bevtarget app``; the script is ``main.py``, the stages are in ``pages_*.py``,
the shell (sidebar, gating, dispatch) in ``shell.py``. See ``docs/APP.md``.
"""
