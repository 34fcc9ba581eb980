# roleswitch — the short names for the scripts in scripts/.
.PHONY: setup test lint clean

setup:
	bash scripts/setup.sh

test:
	bash scripts/test.sh

lint:
	.venv/bin/ruff check .

clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log .venv/.roleswitch-build
