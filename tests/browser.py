"""Headless Chromium for the tests that render a page or connect a browser: where it is, and
the flags every such test starts it with (each adds its own: a window size, a screenshot…).

The flags keep it off this machine's closed network (no background requests, no component
updates) and render WebGL in software (SwiftShader), as a CI machine without a GPU needs.
"""

from __future__ import annotations

import shutil

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: ``CHROMIUM`` and the flags common to every test's start of it.
HEADLESS = [
    CHROMIUM,
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]
