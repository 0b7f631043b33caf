# aerotrace: set-up, the main job and the tests.  `make render` and `make test`
# each set up first: Debian packages (when run as root), then a virtual
# environment in .venv with the package installed in editable mode.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# Mesa's EGL, OSMesa and GLX (software OpenGL 4.5 through llvmpipe), the X11
# libraries GLFW loads, Xvfb for the viewer's tests, Chromium (WebGL2 on
# SwiftShader) and glslang for the web viewer's tests, and Python's venv.
DEBS   := python3 python3-venv python3-pip libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 \
          libgl1 libglx-mesa0 xvfb libx11-6 libx11-xcb1 libxrandr2 libxinerama1 libxcursor1 libxi6 \
          chromium fonts-liberation glslang-tools

.PHONY: setup system render figures web test clean

setup: $(STAMP)

system:
	@if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  dpkg -s $(DEBS) >/dev/null 2>&1 || { apt-get update -qq && \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $(DEBS); }; \
	else echo "make: not root or no apt-get; make sure these are installed: $(DEBS)"; fi

$(STAMP): pyproject.toml
	$(MAKE) system
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip "setuptools>=77" wheel
	$(PY) -m pip install -q -e ".[test]"
	touch $(STAMP)

# The main job: the bundled map from the default view, 1280x720, anti-aliased.
render: setup
	mkdir -p out
	$(VENV)/bin/aerotrace render --out out/default.png --samples 2 --force

figures: setup
	$(VENV)/bin/aerotrace figures --out out/figures --samples 2 --force

# The bundled aerodrome as a site for the browser, served on 127.0.0.1:8000.
web: setup
	$(VENV)/bin/aerotrace export-web --out out/web --force
	$(VENV)/bin/aerotrace serve out/web

test: setup
	$(PY) -m pytest

clean:
	rm -rf $(VENV) out tests/out build *.egg-info
