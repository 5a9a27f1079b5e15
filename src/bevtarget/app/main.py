"""The Streamlit script of the bevtarget web app (``bevtarget app`` runs it).

Run it with ``bevtarget app`` (localhost, headless, upload limit set), or directly with
``streamlit run src/bevtarget/app/main.py``. The database it uses: ``$BEVTARGET_APP_DB``
(what ``bevtarget app --db PATH`` sets), else ``$BEVTARGET_HOME/architectures.duckdb``.
"""

from bevtarget.app.shell import run_app

run_app()
