"""Shared test setup: every test session gets its own BEVTARGET_HOME unless one is set."""

from __future__ import annotations

import os
import tempfile

if "BEVTARGET_HOME" not in os.environ:
    os.environ["BEVTARGET_HOME"] = tempfile.mkdtemp(prefix="bevtarget-test-home-")
