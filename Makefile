# roleswitch — the short names for the scripts in scripts/.
.PHONY: demo setup test lint clean

# The main job: the lab scenario of the paper's section 7 with the shipped policy.
demo:
	bash scripts/demo.sh

setup:
	bash scripts/setup.sh

test:
	bash scripts/test.sh

lint:
	.venv/bin/ruff check .

clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log .venv/.roleswitch-build
