# Two commands do everything on a fresh clone (Python 3.11, no ROS installed):
#   make run    the main job: a recorded, reported lockstep run of the shrl graph
#   make test   every test
# Both first run scripts/bootstrap.sh: .venv from requirements.txt, CMake path repair, colcon
# build of ros2_ws. Each of those steps is skipped when already done.
SHELL := /bin/bash
ACTIVATE := . ros2_ws/activate.sh
# Loopback only, and a DDS domain of this run's own unless the caller chose one.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
RUN_OUT ?= runs/main
RUN_EPISODES ?= 15
RUN_SEED ?= 1
# Episode step cap of the main job, so that it lasts minutes, not hours, while the agents learn.
RUN_MAX_STEPS ?= 2000

.PHONY: run test build bench experiment clean distclean

build:
	@./scripts/bootstrap.sh

run: build
	@rm -rf $(RUN_OUT)  # the main job's own folder: each make run starts it afresh
	@$(ACTIVATE) && export ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-$$(( $$$$ % 90 + 10 ))} && \
	  aj run shrl --episodes $(RUN_EPISODES) --seed $(RUN_SEED) --max-steps $(RUN_MAX_STEPS) \
	    --mode lockstep --out $(RUN_OUT)

test: build
	@$(ACTIVATE) && export ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-$$(( $$$$ % 90 + 110 ))} && \
	  python -m pytest $(PYTEST_ARGS)

bench: build
	@$(ACTIVATE) && aj bench

experiment: build
	@$(ACTIVATE) && aj experiment all --trials 3 --out runs/experiment-all

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log

distclean: clean
	rm -rf .venv
