# The polescan farm (docs/farm.md, format/study.md): the rules a study's
# Makefile includes. make runs in the study's root:
#
#   make -C STUDY -j N                  every capture through decode, calibrate (per session), fuse,
#                                       poisson-mesh, fit-model and measure; then results/
#   make -C STUDY -j N THREADS=2        threads per stage (default 1: make -j gives the parallelism)
#   make -C STUDY -j N SLURM=1 SRUN_FLAGS="--partition=batch --time=30"
#                                       every stage as a Slurm job step
#   make -C STUDY -j N BESIDE_MESH_NICE=0
#                                       fit-model and measure at the same CPU priority as
#                                       poisson-mesh (default: niceness 19, docs/farm.md)
#
# Make decides by timestamps which stages to ask; each stage then decides by
# content (its key: tool version, options, sha256 of its inputs) whether its
# tool runs (src/polescan/farm/stage_runner.h). A stage that fails records one
# line and lets every other subject go on; `results` lists the failures and
# make exits non-zero.

ifndef POLESCAN_BIN
$(error POLESCAN_BIN is not set: a study's Makefile (polescan-farm init) sets it)
endif

.DEFAULT_GOAL := all
.SUFFIXES:
.DELETE_ON_ERROR:
MAKEFLAGS += --no-builtin-rules --no-builtin-variables --keep-going
SHELL := /bin/sh

FARM := $(POLESCAN_BIN)/polescan-farm
THREADS ?= 1
SLURM ?=
SRUN_FLAGS ?=
BESIDE_MESH_NICE ?= 19
STAGE = $(FARM) stage --tool-threads $(THREADS) --beside-mesh-nice $(BESIDE_MESH_NICE) $(if $(filter 1 yes true,$(SLURM)),--slurm --srun-flags "$(SRUN_FLAGS)")

-include options.mk

# ---- what is in captures/ ----
STEMS := $(sort $(patsubst captures/%.h5,%,$(filter-out captures/.%,$(wildcard captures/*.h5))))
META := $(foreach s,$(STEMS),work/$s/.farm/meta.mk)
-include $(META)

work/%/.farm/meta.mk: captures/%.h5 $(wildcard subjects.csv) $(FARM)
	@$(FARM) meta $*

SUBJECTS := $(foreach s,$(STEMS),$(if $(ERROR_$s),,$(if $(filter subject,$(KIND_$s)),$s)))
CALIBRATION_CAPTURES := $(foreach s,$(STEMS),$(if $(ERROR_$s),,$(if $(filter calibration-target,$(KIND_$s)),$s)))
SESSIONS := $(sort $(foreach s,$(SUBJECTS) $(CALIBRATION_CAPTURES),$(SESSION_$s)))
$(foreach c,$(CALIBRATION_CAPTURES),$(eval CALIBRATION_OF_$(SESSION_$c) += $c))

# ---- each stage's options, as files whose time changes only with their content ----
FLAG_FILES := $(foreach s,decode calibrate fuse poisson fit measure,work/.farm/flags/$s)
work/.farm/flags/decode: FORCE ; @$(FARM) flags decode -- $(DECODE_FLAGS)
work/.farm/flags/calibrate: FORCE ; @$(FARM) flags calibrate -- $(CALIBRATE_FLAGS)
work/.farm/flags/fuse: FORCE ; @$(FARM) flags fuse -- $(FUSE_FLAGS)
work/.farm/flags/poisson: FORCE ; @$(FARM) flags poisson -- $(POISSON_FLAGS)
work/.farm/flags/fit: FORCE ; @$(FARM) flags fit -- $(FIT_FLAGS)
work/.farm/flags/measure: FORCE ; @$(FARM) flags measure -- $(MEASURE_FLAGS)

tool = $(POLESCAN_BIN)/polescan-$1

# ---- a capture: decode; a subject: fuse, poisson-mesh, fit-model, measure ----
define capture_rules
work/$1/range.h5: captures/$1.h5 work/.farm/flags/decode $(call tool,decode)
	@$$(STAGE) decode --capture $1
endef

define subject_rules
work/$1/cloud.ply: work/$1/range.h5 calibration/$(SESSION_$1).json work/$1/.farm/meta.mk work/.farm/flags/fuse $(call tool,fuse)
	@$$(STAGE) fuse --capture $1 --session $(SESSION_$1)
work/$1/mesh.ply: work/$1/cloud.ply work/.farm/flags/poisson $(call tool,poisson-mesh)
	@$$(STAGE) poisson --capture $1
work/$1/fit.ply work/$1/fit.json &: work/$1/cloud.ply template/body_template.ply template/body_template.json $(wildcard truth/$1/truth.json) work/.farm/flags/fit $(call tool,fit-model)
	@$$(STAGE) fit --capture $1
work/$1/measurements.json work/$1/measurements.csv &: work/$1/fit.ply work/$1/fit.json work/$1/.farm/meta.mk $(wildcard truth/$1/truth.json) work/.farm/flags/measure $(call tool,measure)
	@$$(STAGE) measure --capture $1 $(if $(SEX_$1),--sex $(SEX_$1))
endef

define session_rules
calibration/$1.json: $(foreach c,$(CALIBRATION_OF_$1),work/$c/range.h5 work/$c/.farm/meta.mk) target.json work/.farm/flags/calibrate $(call tool,calibrate)
	@$$(STAGE) calibrate --session $1 $(if $(CALIBRATION_OF_$1),--calibration-captures $(CALIBRATION_OF_$1))
endef

$(foreach s,$(SUBJECTS) $(CALIBRATION_CAPTURES),$(eval $(call capture_rules,$s)))
$(foreach s,$(SUBJECTS),$(eval $(call subject_rules,$s)))
$(foreach s,$(SESSIONS),$(eval $(call session_rules,$s)))

# ---- the study ----
PRODUCTS := $(foreach s,$(SUBJECTS),work/$s/mesh.ply work/$s/measurements.json)

all: results
results: $(PRODUCTS) $(foreach s,$(SESSIONS),calibration/$s.json) FORCE
	@$(FARM) results

# The subjects, calibrations and failures the farm sees, without running anything.
plan:
	@echo "subjects: $(SUBJECTS)"
	@echo "calibration captures: $(CALIBRATION_CAPTURES)"
	@$(foreach s,$(SESSIONS),echo "session $s: calibration $(or $(CALIBRATION_OF_$s),(none))";)
	@$(foreach s,$(STEMS),$(if $(ERROR_$s),echo "unreadable: $(ERROR_$s)";))

FORCE:
.PHONY: all results plan FORCE
