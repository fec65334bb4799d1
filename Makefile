# Particle model of glacier ice on YADE -- every figure, test and study from here.
# All Python runs on Debian's /usr/bin/python3 (YADE is built for it), one thread.
PY      := /usr/bin/python3
export OMP_NUM_THREADS := 1
export MPLBACKEND := Agg
DEB     := yade python3-numpy python3-scipy python3-matplotlib python3-pandas python3-pytest python3-dolfin python3-distributed \
           python3-mpi4py openmpi-bin
STAMP   := build/.setup-done
# the project files a script uses (itself and every project module it imports, transitively)
deps     = $(shell $(PY) -m engines.run.deps $(1))
FIG     := figures
RUNS    := runs

.PHONY: setup test test-slow figures figures-serial bench calibrate calibrate-porosity calibrate-creep calibrate-creep-porous verification glen creep-k finite-strain weertman spreading-shapes mpy-block mpy-pyrunner stability regress regress-update regress-spread clean help

help:
	@echo "make figures   every paper scene that exists, default resolution -> figures/ (FIGURE_JOBS=2 simulations at a time)"
	@echo "make test      fast test suite (installs what it needs first)"
	@echo "make results   report/results.md, the README status block and docs/parameters.md from the runs of make figures"
	@echo "make test-slow the long checks (marked slow)"
	@echo "make bench     cost per particle-step and ratio to bare YADE"
	@echo "make calibrate regenerate data/calibration.json (HCP modulus factor)"
	@echo "make calibrate-porosity  regenerate data/porosity_modulus.json (the lattice's modulus against its porosity)"
	@echo "make calibrate-creep  re-measure the creep lattice constant (raw-mode Glen sweep)"
	@echo "make calibrate-creep-porous  the creep lattice constant at porosity 0.1 under the calving scene's full model (2D) -> data/creep_porosity.json"
	@echo "make glen      Glen's-law sweep (2D and 3D) -> figures/glen_law.png"
	@echo "make creep-k   strain-rate error against the melt period K -> figures/creep_K_study.png"
	@echo "make finite-strain  Glen's A at finite strain with the area rule and flips on and off -> report/finite_strain.md"
	@echo "make weertman   a wide slab against Weertman's exact spreading rate (particles and FEM) -> report/weertman_slab.md"
	@echo "make mpy-block a 1e5-particle 3D block under yade.mpy at 1-3 ranks -> report/mpy_block.md"
	@echo "make fig4      Fig. 4: particle spreading vs full-Stokes FEM -> figures/fig4_spreading.png"
	@echo "make fig4-variants  Fig. 4's block under other creep settings (deviatoric melt energy, slower ice) -> report/fig4_variants.md"
	@echo "make spreading-shapes  three block shapes (aspect 1, 3, 5) at a = 3 and 2 m against the FEM -> report/spreading_shapes.md, figures/spreading_shapes.png"
	@echo "make stability stiff and extreme cases, judged -> report/stability.md"
	@echo "make regress   golden values of every scene's headline numbers (pass/fail table; kernel=haswell|sandybridge)"
	@echo "make regress-spread  re-measure which goldens are chaotic and their tolerances (dt moved by 1-3 ulp)"
	@echo "make calving-map  outcome map of the calving block (arrest/calving/grinding over start, damping, eps_c, shear) -> report/calving_map.md"
	@echo "make surge-study  P(surge | f) over more seeds, phase measure, Fig. 3B fit and surge speed -> report/surge_study.md"
	@echo "make slope-damping  the slope's end members under each damping and at a = 2.5 to 1.67 m -> report/slope_damping.md"
	@echo "make slope-damping-fine  the unanchored slope block at a = 1.25 m (read by make slope-damping when present)"
	@echo "make calving-changes  the map's arrest cells with a waterline notch or a bed drop under the front (issue 16) -> report/calving_changes.md"
	@echo "make calving-contacts  the bed-drop cells with contacts softer than the bonds, beside the same runs without and with the dashpot C' (issue 16) -> report/calving_contacts.md"
	@echo "make calving-disorder the map's band and the bed-drop cell with Weibull-disordered bond strengths (m = 3, 1.5), three seeds (issue 16) -> report/calving_disorder.md"
	@echo "make calving-strength the calving bed-drop cells at eps_c = 1.5e-4 to 3e-4 (a = 0.5 and 1 m) and the paper geometry in 10 m of water (issue 16) -> report/calving_strength.md"
	@echo "make calving-overhang the bed drop lengthened to a 12-18 m overhang at eps_c = 1e-4 to 5e-4, blocks 30-60 m long, settled and at a = 0.5 m too (issue 16) -> report/calving_overhang.md, Figs. 2 and 3A of the 60 m block"
	@echo "make full-model  the static modulus, Poisson ratio, failure strain, Archimedes draft, Glen sweep and Fig. 4 under issue 16's full model beside the defaults -> report/full_model.md"
	@echo "make calving-modulus  the full model at porosity 0.1 with the assembly at the paper's E = 1e9 Pa, eps_c 1e-4 and 1.5e-4, three seeds (issue 16) -> report/calving_modulus.md"
	@echo "make calving-validation  calving.py's default cell at eps_c 1.75e-4, 2e-4 and the paper's 3e-4, settled first, held-out seeds 4-9, and at a = 0.5 m (issue 16) -> report/calving_validation.md"
	@echo "make calving-robust  the bed-drop cell that calves at 20 s, at a = 0.5 m (local damping, D from C', the dashpot C'), the paper's geometry at a = 0.5 m, and porosity 0.1 (issue 16) -> report/calving_robust.md"
	@echo "make calving-3d  3D calving slab (30 x 10 x 30 m), three seeds, fragment spectrum against Eq. 2 (D = 3) beside 2D -> report/calving_3d.md, figures/calving_3d.png"
	@echo "make calving-3d-checks  the 3D slab at a = 1 m (to 3 s) and with C'-derived damping (to 2 s), seed 1 (shown by make calving-3d when present)"

# Idempotent: checks the Debian packages and installs only what is missing.
setup: $(STAMP)
$(STAMP): Makefile
	@missing=""; for p in $(DEB); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi
	@$(PY) -c "import sys; sys.path.insert(0,'/usr/lib/x86_64-linux-gnu/yade-double/py'); import yade, numpy, scipy, matplotlib, pandas, pytest, dolfin, distributed, mpi4py" 2>/dev/null
	@mkdir -p build && touch $(STAMP)

test: setup
	$(PY) -m pytest -q -m "not slow"

test-slow: setup
	$(PY) -m pytest -q -m slow

# ---------------------------------------------------------------- figures
# make figures: the K study first and alone (its wall times are its result), then every other sweep
# FIGURE_JOBS at a time (make -j) with at most FIGURE_JOBS simulations running at once: each run takes
# a CPU slot before it builds anything (GLACIER_SLOTS, engines/run/slots.py), so a batch of jobs=2 beside
# another waits instead of oversubscribing the cores; then the results page.  make figures-serial: the
# same targets one after another, as before.  make figures writes its own wall time, its slots and the
# machine's cores to runs/make_figures.json, which the results page and the README's status block report with
# how many of the figure runs it made (a make figures with nothing stale makes none).  Fig. 4 comes first: its
# one run is the longest (~4 min), and started last it would run alone at the end.
FIGURE_JOBS ?= 2
FIGURE_PARTS := fig4 glen fig5 fig6 fig7 fig3b fig2 fig3a verification
figures: | setup
	mkdir -p $(RUNS) && date +%s > $(RUNS)/.figures_start
	$(MAKE) creep-k
	GLACIER_SLOTS=$(FIGURE_JOBS) $(MAKE) -j$(FIGURE_JOBS) $(FIGURE_PARTS)
	printf '{"start": %s, "end": %s, "jobs": %s, "cores": %s}\n' "$$(cat $(RUNS)/.figures_start)" "$$(date +%s)" \
	  $(FIGURE_JOBS) "$$(getconf _NPROCESSORS_ONLN)" > $(RUNS)/make_figures.json
	$(MAKE) results
figures-serial: creep-k $(FIGURE_PARTS) results

verification: $(FIG)/verification_elastic_brittle.png

$(RUNS)/verify/pull/summary.json: $(call deps,yade_scripts/tension.py) data/calibration.json | setup
	CI=1 $(PY) yade_scripts/tension.py out=$(RUNS)/verify/pull load=pull t_end=1.5 strain_rate=1e-3 local_damping=0.2 record_every=0.002
$(RUNS)/verify/static/summary.json: $(call deps,yade_scripts/tension.py) data/calibration.json | setup
	CI=1 $(PY) yade_scripts/tension.py out=$(RUNS)/verify/static snapshots=[0]
$(RUNS)/verify/cantilever/summary.json: $(call deps,yade_scripts/cantilever.py) data/calibration.json | setup
	CI=1 $(PY) yade_scripts/cantilever.py out=$(RUNS)/verify/cantilever snapshots=[0]
$(RUNS)/verify/vibration/summary.json: $(call deps,yade_scripts/vibration.py) data/calibration.json | setup
	CI=1 $(PY) yade_scripts/vibration.py out=$(RUNS)/verify/vibration dt=2.4e-4 t_end=2.4 record_every=0.0005

$(FIG)/verification_elastic_brittle.png: $(call deps,analysis/plot_verification.py) $(RUNS)/verify/pull/summary.json \
		$(RUNS)/verify/static/summary.json $(RUNS)/verify/cantilever/summary.json $(RUNS)/verify/vibration/summary.json
	$(PY) analysis/plot_verification.py $(RUNS)/verify $@

# Glen's law: yade-batch table run through python3 (engines/run/batch.py), then the fit
GLEN_RUNS = $(shell sed -n "s/^\(glen[23]d_[^ ]*\) .*/runs\/glen\/\1/p" data/glen_creep.table)
glen: $(FIG)/glen_law.png
$(RUNS)/glen/.done: $(call deps,yade_scripts/glen_creep.py engines/run/batch.py) data/glen_creep.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/glen_creep.table yade_scripts/glen_creep.py jobs=2
	touch $@
$(FIG)/glen_law.png: $(RUNS)/glen/.done $(call deps,analysis/glen_fit.py)
	$(PY) analysis/glen_fit.py out=$(RUNS)/glen/fit.json fig=$@ $(GLEN_RUNS)

calibrate-creep: setup
	$(PY) -m engines.run.batch data/glen_creep.table yade_scripts/glen_creep.py jobs=2 creep_mode=raw 'out=runs/glen_raw/{description}'
	$(PY) analysis/glen_fit.py calibrate=1 $(patsubst runs/glen/%,runs/glen_raw/%,$(GLEN_RUNS))
	# melt_energy=deviatoric: raw at A = 2e-20, the A_raw the calibrated sweep runs at (raw at the table's
	# 8e-20 the 3e5 Pa point is inertia-limited: c 3.5 against 4.8 below it)
	$(PY) -m engines.run.batch data/glen_creep.table yade_scripts/glen_creep.py jobs=2 creep_mode=raw A=2e-20 \
	  melt_energy=deviatoric 'out=runs/glen_raw_deviatoric/{description}'
	$(PY) analysis/glen_fit.py calibrate=1 $(patsubst runs/glen/%,runs/glen_raw_deviatoric/%,$(GLEN_RUNS))

# make calibrate-creep-porous: c of the lattice with a tenth of its bonds broken at start, under the calving scene's
# full model (E raised by the porosity's softening, C' as a dashpot, no local damping), raw 2D sweep at
# A_raw = 2e-20 without mass scaling, both melt energies (yade_scripts/studies/creep_porosity.py; measured: 8 runs,
# 11 min on one core beside two other runs) -> data/creep_porosity.json, which scenes read at porosity 0.1 (kept
# out of data/calibration.json, so that it does not make every creep run stale).
calibrate-creep-porous: setup
	$(PY) -m yade_scripts.studies.creep_porosity jobs=$(if $(jobs),$(jobs),2)

CREEPK_RUNS = $(shell sed -n "s/^\(k[0-9]*\|th[0-9.]*\) .*/runs\/creep_k\/\1/p" data/creep_k.table)
creep-k: $(FIG)/creep_K_study.png
$(RUNS)/creep_k/.done: $(call deps,yade_scripts/glen_creep.py engines/run/batch.py) data/creep_k.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/creep_k.table yade_scripts/glen_creep.py jobs=1
	touch $@
$(FIG)/creep_K_study.png: $(RUNS)/creep_k/.done $(call deps,analysis/creep_k_plot.py)
	$(PY) analysis/creep_k_plot.py out=$(RUNS)/creep_k/k_study.csv fig=$@ $(CREEPK_RUNS)

# make finite-strain: is Glen's A the same with the finite-strain machinery (area rule, Delaunay flips)
# on and off?  Five schemes on one 2D block compressed to ~20 % strain (data/finite_strain.table), A in
# strain windows -> report/finite_strain.md and figures/finite_strain.png (not part of make figures).
FS_RUNS = $(shell sed -n "s/^\([a-z0-9_]*\) .*runs\/finite_strain.*/runs\/finite_strain\/\1/p" data/finite_strain.table)
finite-strain: report/finite_strain.md
$(RUNS)/finite_strain/.done: $(call deps,yade_scripts/glen_creep.py engines/run/batch.py) data/finite_strain.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/finite_strain.table yade_scripts/glen_creep.py jobs=$(if $(jobs),$(jobs),2)
	touch $@
report/finite_strain.md: $(RUNS)/finite_strain/.done $(call deps,analysis/finite_strain.py)
	$(PY) analysis/finite_strain.py md=$@ fig=$(FIG)/finite_strain.png $(FS_RUNS)

# make weertman: the analytic check of gravity-driven spreading.  A slab ten times wider than thick on a
# frictionless bed stretches at Weertman's e = A (rho g H / 4)^3 away from its fronts; the particle runs of
# data/weertman.table (spreading.py, with the finite-strain machinery on and off, at three simulated A, with each
# melt energy, at a = 3 and 1.5 m) and the FEM on the same slab against it -> report/weertman_slab.md (not part
# of make figures: 2-50 min per run, about 3 CPU-hours in all).
WEERTMAN_RUNS = $(shell sed -n "s/^\(W[^ ]*\) .*/runs\/weertman\/\1/p" data/weertman.table)
.PHONY: weertman
weertman: report/weertman_slab.md
$(RUNS)/weertman/.done: $(call deps,yade_scripts/spreading.py engines/run/batch.py) data/weertman.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/weertman.table yade_scripts/spreading.py jobs=$(if $(jobs),$(jobs),2)
	touch $@
report/weertman_slab.md: $(RUNS)/weertman/.done $(call deps,analysis/weertman_slab.py)
	$(PY) analysis/weertman_slab.py md=$@ fem=1 $(WEERTMAN_RUNS)

# make fig4-variants: Fig. 4's block under changed creep settings (data/fig4_variants.table: the deviatoric melt
# energy with and without the finite-strain machinery, and a 4 times slower simulated ice), each against the
# same FEM as make fig4 -> report/fig4_variants.md (not part of make figures: about 30 CPU-min).
FIG4V_NAMES = $(shell sed -n "s/^\([A-Za-z0-9_.-]*\) .*'runs\/fig4_variants.*/\1/p" data/fig4_variants.table)
.PHONY: fig4-variants
fig4-variants: report/fig4_variants.md
$(RUNS)/fig4_variants/.done: $(call deps,yade_scripts/spreading.py engines/run/batch.py) data/fig4_variants.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/fig4_variants.table yade_scripts/spreading.py jobs=$(if $(jobs),$(jobs),2)
	touch $@
report/fig4_variants.md: $(RUNS)/fig4_variants/.done $(FIG)/fig4_spreading.png $(call deps,analysis/fig4_variants.py analysis/spreading_compare.py)
	for n in $(FIG4V_NAMES); do $(PY) analysis/spreading_compare.py run=$(RUNS)/fig4_variants/$$n/particles \
	  out=$(RUNS)/fig4_variants/$$n fig=$(RUNS)/fig4_variants/$$n/fig4.png || exit 1; done
	$(PY) analysis/fig4_variants.py md=$@ base=$(RUNS)/fig4 $(addprefix $(RUNS)/fig4_variants/,$(FIG4V_NAMES))

# make spreading-shapes: gravity-driven spreading beyond Fig. 4's block.  Three shapes (30 x 30, 60 x 20 and
# 100 x 20 m) at a = 3 and 2 m and a 150 x 30 m block at 3 m, all with one set of settings (spreading.py's: the deviatoric melt
# energy, linear volume rule, flips) and the simulated E and A from one rule each, then variants (no flips, Fig. 4's
# former settings, the deviatoric energy with the former area rule) (data/spreading_shapes.table), each against the FEM on the
# same block -> report/spreading_shapes.md and figures/spreading_shapes.png (not part of make figures).
SHAPES_NAMES = $(shell sed -n "s/^\(S[^ ]*\) .*/\1/p" data/spreading_shapes.table)
.PHONY: spreading-shapes
spreading-shapes: report/spreading_shapes.md
$(RUNS)/spreading_shapes/.done: $(call deps,yade_scripts/spreading.py engines/run/batch.py) data/spreading_shapes.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/spreading_shapes.table yade_scripts/spreading.py jobs=$(if $(jobs),$(jobs),2)
	touch $@
report/spreading_shapes.md: $(RUNS)/spreading_shapes/.done $(call deps,analysis/spreading_shapes.py analysis/spreading_compare.py)
	for n in $(SHAPES_NAMES); do $(PY) analysis/spreading_compare.py run=$(RUNS)/spreading_shapes/$$n fem_cache=data/fem_shapes \
	  fig=$(RUNS)/spreading_shapes/$$n/compare/outline.png || exit 1; done
	$(PY) analysis/spreading_shapes.py md=$@ fig=$(FIG)/spreading_shapes.png $(addprefix $(RUNS)/spreading_shapes/,$(SHAPES_NAMES))

# make mpy-block: YADE's MPI mode (yade.mpy) on one 100 800-particle elastic-brittle 3D block at 1, 2 and 3
# ranks (rank 0 is mpy's master and holds no particles) -> report/mpy_block.md and .json (~30 min for two
# repeats on 2 loaded cores).  make mpy-pyrunner: what the project's Python engines see and do under mpy.
mpy-block: setup
	$(PY) docs/experiments/mpy_block.py out=report/mpy_block.md
mpy-pyrunner: setup
	mpiexec --allow-run-as-root --oversubscribe -n 3 $(PY) docs/experiments/mpy_pyrunner.py

# ---------------------------------------------------------------- Figs. 2 and 3A: calving (issue 4)
# make fig2 fig3a: the three seeded runs of data/calving.table (yade_scripts/calving.py's model, issue 16's full
# model at eps_c = 1.5e-4, and the paper's start, a 60 m block whose front 15 m stands over a floor 10 m deeper, in
# 20 m of water, 20 s), then the snapshots (first seed) and the fragment spectra with the Eq. 2 fits (table
# runs/calving/fits.md).  Measured: 715-745 s per run on one core (make calving-modulus's same cell).
CALVING_RUNS := $(RUNS)/calving/seed1 $(RUNS)/calving/seed2 $(RUNS)/calving/seed3
.PHONY: fig2 fig3a
fig2: $(FIG)/fig2_calving.png
fig3a: $(FIG)/fig3a_fragments.png
$(RUNS)/calving/.done: $(call deps,yade_scripts/calving.py engines/run/batch.py) data/calving.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/calving.table yade_scripts/calving.py jobs=2
	touch $@
$(FIG)/fig2_calving.png: $(RUNS)/calving/.done $(call deps,analysis/calving_figures.py)
	$(PY) analysis/calving_figures.py fig2=$@ times=0,1,2,5,10,20 $(RUNS)/calving/seed1
$(FIG)/fig3a_fragments.png: $(RUNS)/calving/.done $(call deps,analysis/calving_figures.py)
	$(PY) analysis/calving_figures.py fig3a=$@ table=$(RUNS)/calving/fits.md $(CALVING_RUNS)

# ---------------------------------------------------------------- calving outcome map (issue 16)
# make calving-map: the runs of data/calving_map.table (yade_scripts/calving.py to 20 s over the start -- paper,
# settled (fracture_start), cryostatic --, the damping, eps_c and the shear criterion, seeds 1-3 near the class
# boundaries), one at a time, then report/calving_map.md: each run's class (arrest, calving, grinding, partial;
# analysis/calving_outcome.py) early and late with its numbers, and the seeds in each class per cell.
# Measured: 89-257 s a run with local damping, 369-398 s with the dashpot (one core of a busy machine), 24 runs.
# A run stopped by the stability guard makes the batch end non-zero; the report still lists it (not classified).
CALVING_MAP_RUNS = $(shell sed -n "s/^\([a-z][^ ]*_seed[0-9]*\) .*/runs\/calving_map\/\1/p" data/calving_map.table)
.PHONY: calving-map
calving-map: report/calving_map.md
$(RUNS)/calving_map/.done: $(call deps,yade_scripts/calving.py engines/run/batch.py) data/calving_map.table data/calibration.json | setup
	-$(PY) -m engines.run.batch data/calving_map.table yade_scripts/calving.py jobs=$(if $(jobs),$(jobs),1)
	touch $@
report/calving_map.md: $(RUNS)/calving_map/.done $(call deps,analysis/calving_outcome.py)
	$(PY) analysis/calving_outcome.py $(CALVING_MAP_RUNS) out=$@ > /dev/null

# A study of analysis/calving_changes.py's pages: $(1) its name (table data/$(1).table, runs in runs/$(1),
# page report/$(1).md and figures/$(1)_spectra.png, target $(1) with - for _), $(2) the page, $(3) the table's
# lines run at a time unless jobs= is given, $(4) further run folders shown as the reference.
define calving_page_study
$(1)_RUNS = $$(shell sed -n "s/^\([A-Za-z][^ ]*_seed[0-9]*\) .*/runs\/$(1)\/\1/p" data/$(1).table)
.PHONY: $(subst _,-,$(1))
$(subst _,-,$(1)): report/$(1).md
$$(RUNS)/$(1)/.done: $$(call deps,yade_scripts/calving.py engines/run/batch.py) data/$(1).table data/calibration.json | setup
	-$$(PY) -m engines.run.batch data/$(1).table yade_scripts/calving.py jobs=$$(if $$(jobs),$$(jobs),$(3))
	touch $$@
report/$(1).md: $$(RUNS)/$(1)/.done $$(call deps,analysis/calving_changes.py) $$(addsuffix /manifest.json,$(4))
	$$(PY) analysis/calving_changes.py $$($(1)_RUNS) $(4) page=$(2) out=$$@ fig=$$(FIG)/$(1)_spectra.png > /dev/null
endef

# make calving-changes: issue 16's smallest geometry changes (waterline notch, bed drop; yade_scripts/calving.py
# notch_depth, notch_height, bed_drop_x, bed_drop_depth) on the map's arrest cells (paper start, D = 0.13 and
# D = 0.258, eps_c = 1e-4, shear 0.35): the runs of data/calving_changes.table one at a time, then
# report/calving_changes.md and figures/calving_changes_spectra.png (analysis/calving_changes.py:
# calving_outcome's classes per run and cell, the spectra of the runs that broke up), with the map's
# unchanged runs of those cells as the reference where make calving-map has made them.
# Measured: 268-640 s a run (one core of a machine shared with two other runs), 11 runs, 83 min in all.
CALVING_CHANGES_REF = $(wildcard $(RUNS)/calving_map/paper_D0.13_e1e-4_s0.35_seed* $(RUNS)/calving_map/paper_D0.258_e1e-4_s0.35_seed*)
$(eval $(call calving_page_study,calving_changes,changes,1,$$(CALVING_CHANGES_REF)))

# make calving-contacts: issue 16's contacts softer than the bonds (yade_scripts/calving.py contact_stiffness,
# engines/yade/contacts.py) on the 6 m bed-drop cells of make calving-changes (D = 0.13 and D = 0.258, seeds 1-3),
# each beside the same run with contacts as stiff as the bonds, and the D = 0.258 seeds with the paper's C' as a
# dashpot (dashpot_mode full) in place of the local damping: data/calving_contacts.table, then
# report/calving_contacts.md and figures/calving_contacts_spectra.png (analysis/calving_changes.py page=contacts).
$(eval $(call calving_page_study,calving_contacts,contacts,1,))

# make calving-robust: issue 16's robustness table for the one cell that still calves at 20 s (the 6 m bed drop
# at D = 0.258, eps_c = 1e-4): at a = 0.5 m with the same D, with D from C' at that a (0.81), with C' as a full
# dashpot, and without the bed drop (D = 0.258, and the dashpot for seed 1), and with porosity 0.1, beside the cell
# itself; three seeds each, one for D from C' (data/calving_robust.table, ~550 CPU-min: an a = 0.5 m run costs ~22
# CPU-min, 15x one at 1 m, ~75 with the dashpot), then report/calving_robust.md and figures/calving_robust_spectra.png.
$(eval $(call calving_page_study,calving_robust,robust,2,))

# make calving-disorder: issue 16's map against disordered bond strengths (yade_scripts/calving.py strength_weibull:
# Weibull m = 3 and 1.5, mean 1) at the paper's start and geometry across the map's arrest-to-grinding band
# (D = 0.1-0.2, eps_c = 1e-4, and 3e-4 for m = 1.5) and on the 6 m bed drop at D from C', three seeds each
# (data/calving_disorder.table, 42 runs, ~50 CPU-min), then report/calving_disorder.md and
# figures/calving_disorder_spectra.png, with the equal-strength runs of the same cells from make calving-map and
# make calving-robust beside them where those have been made.
CALVING_DISORDER_REF = $(wildcard $(foreach d,0.1 0.12 0.13 0.15 0.2,$(RUNS)/calving_map/paper_D$(d)_e1e-4_s0.35_seed*) \
  $(RUNS)/calving_map/paper_D0.1_e3e-4_s0.35_seed* $(RUNS)/calving_robust/D0.258_drop6_a1_seed*)
$(eval $(call calving_page_study,calving_disorder,disorder,2,$$(CALVING_DISORDER_REF)))

# make calving-strength: issue 16's calving cells (the 6 m bed drop at the paper's start) across the paper's eps_c
# range: at 3e-4, a = 0.5 m under C' as a full dashpot and under D = 0.258 (seed 1 each, for their cost), and
# a = 1 m at D from C' at 1.5e-4, 2e-4 and 3e-4 (seeds 1-3), and the paper's geometry in 10 m of water at 2e-4 (seeds
# 1-3): data/calving_strength.table, then report/calving_strength.md and
# figures/calving_strength_spectra.png, with the eps_c = 1e-4 runs of the same cells from make calving-robust
# beside them where those have been made.
CALVING_STRENGTH_REF = $(wildcard $(RUNS)/calving_robust/D0.258_drop6_a1_seed* $(RUNS)/calving_robust/D0.258_drop6_a0.5_seed1 \
  $(RUNS)/calving_robust/dashpot_full_drop6_a0.5_seed1)
$(eval $(call calving_page_study,calving_strength,strength,2,$$(CALVING_STRENGTH_REF)))

# make calving-overhang: issue 16's bed drop lengthened at the paper's eps_c (the one change the bond-utilisation scan,
# docs/experiments/calving_bond_utilisation.py, found loading the block past 3e-4): overhangs of 12, 15 and 18 m at
# eps_c = 3e-4, 15 m at 2e-4 and 5e-4, 15 m at 3e-4 settled first (fracture from 10 s), three seeds each, at a = 1 m
# with D from C', 15 m at a = 0.5 m (seed 1), and 15 m in front of blocks 40-60 m long (the list in
# data/calving_overhang.table): that table, then report/calving_overhang.md and figures/calving_overhang_spectra.png,
# with the 6 m bed drop at 3e-4 from make calving-strength beside them.
# Also the paper's Fig. 2 and Fig. 3A drawn for the cell that calves most reliably, the 60 m block's 15 m overhang at
# eps_c = 2e-4 and a = 0.5 m (five seeds, about 50 min each): figures/calving_overhang_fig2.png (seed 1's snapshots),
# figures/calving_overhang_fig3a.png and report/calving_overhang_fits.md (analysis/calving_figures.py).
CALVING_OVERHANG_REF = $(wildcard $(RUNS)/calving_strength/D0.258_drop6_a1_e3e-4_seed*)
$(eval $(call calving_page_study,calving_overhang,overhang,2,$$(CALVING_OVERHANG_REF)))
CALVING_OVERHANG_FIG = $(addprefix $(RUNS)/calving_overhang/D0.258_L60_drop15_a0.5_e2e-4_seed,1 2 3 4 5)
calving-overhang: $(FIG)/calving_overhang_fig2.png $(FIG)/calving_overhang_fig3a.png
$(FIG)/calving_overhang_fig2.png: $(RUNS)/calving_overhang/.done $(call deps,analysis/calving_figures.py)
	$(PY) analysis/calving_figures.py fig2=$@ times=0,1,2,5,10,20 $(firstword $(CALVING_OVERHANG_FIG))
$(FIG)/calving_overhang_fig3a.png: $(RUNS)/calving_overhang/.done $(call deps,analysis/calving_figures.py)
	$(PY) analysis/calving_figures.py fig3a=$@ table=report/calving_overhang_fits.md $(CALVING_OVERHANG_FIG) > /dev/null
# make calving-modulus: the issue's model in full at HiDEM's porosity 0.1 with the assembly at the paper's modulus
# (E = 1.35e9 Pa: the porosity leaves the lattice 0.74 of its intact modulus, data/porosity_modulus.json) at
# eps_c = 1e-4 and 1.5e-4, seeds 1-3 (data/calving_modulus.table, about 12 min a run), then report/calving_modulus.md
# and figures/calving_modulus_spectra.png, with make calving-overhang's porosity-0.1 runs at E = 1e9 Pa beside them
# where those have been made.
CALVING_MODULUS_REF = $(wildcard $(foreach e,1e-4 1.5e-4 2e-4,$(RUNS)/calving_overhang/hidem_dashpot_L60_drop15_p0.1_e$(e)_seed*))
$(eval $(call calving_page_study,calving_modulus,modulus,2,$$(CALVING_MODULUS_REF)))
# make calving-validation: the checks on calving.py's default cell (the full model above at eps_c = 1.5e-4) that its
# choice on seeds 1-3 never saw: eps_c = 1.75e-4, 2e-4 and the paper's 3e-4 (seeds 1-3), the same block settled first (no
# bond breaks before fracture_start = 10 s, t_end 30 s; seeds 1-3), held-out seeds 4-9 and a = 0.5 m (seed 1; about 16x
# the cost of a = 1 m) (data/calving_validation.table; measured: 952-1308 s a run, 1109-1823 s settled, three runs on two
# cores; 840-900 s two at a time after the faster engines), then report/calving_validation.md and
# figures/calving_validation_spectra.png, with make calving-modulus's 1.5e-4 runs beside them where they exist.
CALVING_VALIDATION_REF = $(wildcard $(RUNS)/calving_modulus/hidem_dashpot_L60_drop15_p0.1_E1.35e9_e1.5e-4_seed*)
$(eval $(call calving_page_study,calving_validation,validation,2,$$(CALVING_VALIDATION_REF)))

# And the same two figures for the issue's model in full (HiDEM's rule, the dashpot C', no local damping) at HiDEM's
# porosity 0.1 and eps_c = 1.5e-4, a = 1 m, the cell of that model where most seeds meet every criterion (six seeds,
# about 12 min each): figures/calving_model_fig2.png (seed 1), figures/calving_model_fig3a.png, report/calving_model_fits.md.
CALVING_MODEL_FIG = $(addprefix $(RUNS)/calving_overhang/hidem_dashpot_L60_drop15_p0.1_e1.5e-4_seed,1 2 3 4 5 6)
calving-overhang: $(FIG)/calving_model_fig2.png $(FIG)/calving_model_fig3a.png
$(FIG)/calving_model_fig2.png: $(RUNS)/calving_overhang/.done $(call deps,analysis/calving_figures.py)
	$(PY) analysis/calving_figures.py fig2=$@ times=0,1,2,5,10,20 $(firstword $(CALVING_MODEL_FIG))
$(FIG)/calving_model_fig3a.png: $(RUNS)/calving_overhang/.done $(call deps,analysis/calving_figures.py)
	$(PY) analysis/calving_figures.py fig3a=$@ table=report/calving_model_fits.md $(CALVING_MODEL_FIG) > /dev/null

# ---------------------------------------------------------------- 3D calving slab (issue 19)
# make calving-3d: the three seeds of data/calving3d.table (yade_scripts/calving.py, dim=3, 30 x 10 x 30 m in
# 20 m of water, a = 1.5 m, local damping 0.321, t_end = 5 s), one at a time, then report/calving_3d.md and
# figures/calving_3d.png (analysis/calving_3d.py: outcome class, cost, Eq. 2 fits with tau free and fixed at
# 5/3, likelihood-ratio test at 1, 2 and 5 s), with the 2D runs at calving.py's former defaults (pinned in data/calving2d.table,
# runs/calving2d/seed*, about 120 s each) and the runs
# of make calving-3d-checks (data/calving3d_checks.table, seed 1: a = 1 m to 3 s, and a = 1.5 m with C'-derived
# damping to 2 s) beside them where they exist.  Measured: see report/calving_3d.md (cost table).
CALVING_3D_RUNS := $(RUNS)/calving3d/seed1 $(RUNS)/calving3d/seed2 $(RUNS)/calving3d/seed3
.PHONY: calving-3d calving-3d-checks
calving-3d: report/calving_3d.md
calving-3d-checks: $(RUNS)/calving3d_checks/.done
$(RUNS)/calving3d/.done: $(call deps,yade_scripts/calving.py engines/run/batch.py) data/calving3d.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/calving3d.table yade_scripts/calving.py jobs=$(if $(jobs),$(jobs),1)
	touch $@
$(RUNS)/calving3d_checks/.done: $(call deps,yade_scripts/calving.py engines/run/batch.py) data/calving3d_checks.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/calving3d_checks.table yade_scripts/calving.py jobs=$(if $(jobs),$(jobs),1)
	mkdir -p $(@D) && touch $@
$(RUNS)/calving2d/.done: $(call deps,yade_scripts/calving.py engines/run/batch.py) data/calving2d.table data/calibration.json | setup
	$(PY) -m engines.run.batch data/calving2d.table yade_scripts/calving.py jobs=$(if $(jobs),$(jobs),2)
	touch $@
report/calving_3d.md: $(RUNS)/calving3d/.done $(RUNS)/calving2d/.done $(call deps,analysis/calving_3d.py)
	$(PY) analysis/calving_3d.py $(CALVING_3D_RUNS) $(wildcard $(RUNS)/calving2d/seed[0-9] $(RUNS)/calving3d_a1/seed1 \
	  $(RUNS)/calving3d_dC/seed1) times=1,2,5 out=$@ fig=$(FIG)/calving_3d.png > /dev/null

# ---------------------------------------------------------------- Fig. 4: spreading vs full Stokes (issue 6)
# make fig4: the particle spreading run at spreading.py's defaults (a = 1.5 m, 20 particles across, 7 physical
# years = 698.6 s simulated at E = 1e8; the creep settings of make spreading-shapes, none tuned on a spreading
# benchmark), the FEM outlines (analysis/fem/ at its converged default, run once and cached in data/fem_fig4/,
# ~10 s), the table runs/fig4/fig4_compare.{csv,md} and figures/fig4_spreading.png.  Measured: the particle run
# reaches 7 yr in 363 s wall with the other core busy (make fig4-variants; 207 s at a = 2 m).  An unstable run (exit 3) still makes the figure from
# the snapshots it wrote; an FEM change needs rm data/fem_fig4/*.
FIG4_RUN := $(RUNS)/fig4/particles
.PHONY: fig4
fig4: $(FIG)/fig4_spreading.png
$(FIG4_RUN)/manifest.json: $(call deps,yade_scripts/spreading.py) data/calibration.json | setup
	$(PY) yade_scripts/spreading.py out=$(FIG4_RUN) || test $$? -eq 3
$(FIG)/fig4_spreading.png: $(FIG4_RUN)/manifest.json $(call deps,analysis/spreading_compare.py)
	$(PY) analysis/spreading_compare.py run=$(FIG4_RUN) out=$(RUNS)/fig4 fig=$@

# make full-model: issue 16's full model (porosity 0.1 with the modulus kept, C' as Eq. 1's dashpot, no local
# damping) on the runs behind the status rows (static modulus and Poisson ratio, pull to failure, a floating block's
# draft, the 2D Glen sweep, Fig. 4's block against the FEM), each beside the same run at the scene's defaults
# (yade_scripts/studies/full_model.py, runs/full_model/{defaults,full}/*), then report/full_model.md
# (analysis/full_model.py).
.PHONY: full-model
full-model: report/full_model.md
$(RUNS)/full_model/.done: $(call deps,yade_scripts/studies/full_model.py yade_scripts/tension.py yade_scripts/block.py \
		yade_scripts/glen_creep.py yade_scripts/spreading.py) data/glen_creep.table data/porosity_modulus.json \
		data/calibration.json data/creep_porosity.json | setup
	$(PY) -m yade_scripts.studies.full_model jobs=$(if $(jobs),$(jobs),2)
	touch $@
report/full_model.md: $(RUNS)/full_model/.done $(call deps,analysis/full_model.py analysis/glen_fit.py)
	$(PY) analysis/full_model.py runs=$(RUNS)/full_model out=$@ > /dev/null

# ---------------------------------------------------------------- studies
bench: setup
	$(PY) -m yade_scripts.studies.bench report=report/bench.md $(if $(quick),quick=$(quick)) $(if $(only),only=$(only)) $(if $(repeat),repeat=$(repeat)) $(if $(record_steps),record_steps=$(record_steps))

# make regress kernel=haswell: the same cases under another CPU's kernels (native, haswell, sandybridge)
regress: setup
	$(PY) -m yade_scripts.studies.regress jobs=2 $(if $(kernel),kernel=$(kernel))

regress-update: setup
	$(PY) -m yade_scripts.studies.regress jobs=2 update=1

# every case again with dt moved by -3..+3 ulp: classifies each golden as deterministic or chaotic and sets
# the chaotic ones' tolerances to 3 x the largest deviation measured (writes data/golden.json; ~15 min)
regress-spread: setup
	$(PY) -m yade_scripts.studies.regress jobs=2 spread=1

stability: setup
	$(PY) -m yade_scripts.studies.stability out=report jobs=2

calibrate: setup
	$(PY) -m yade_scripts.studies.calibrate
calibrate-porosity: setup
	$(PY) -m yade_scripts.studies.calibrate part=porosity

clean:
	rm -rf build $(RUNS)

# ---------------------------------------------------------------- error against run time (issue 7)
# make report: every verification's error against wall time, one knob at a time -> report/report.md
# (24 min measured, one run at a time); make report quick=1: a ~2-3 min smoke run of the same;
# make report render=1: rebuild report.md and the plots from the last run's CSVs (no runs);
# make report only=fragments,spreading: rerun those entries and keep the others (the header says which
# revision measured which entry).
.PHONY: report
report: setup
	$(PY) -m yade_scripts.studies.report out=report $(if $(quick),quick=$(quick)) $(if $(jobs),jobs=$(jobs)) \
	  $(if $(render),render=$(render)) $(if $(only),only=$(only))

# ---------------------------------------------------------------- slope and surge (issue 5)
# Paper Figs. 5, 6, 7 and 3B from one sweep of the anchored fraction of the lower base
# (data/slope_anchors.table: 18 runs of yade_scripts/slope.py, a = 2.5 m, t_end = 15 s, two at a time: 16 with
# creep on, 132-255 s each in the sweep of runs/slope (two at a time, manifests), and 2 creep-off comparison runs).
# fig5: the surging run with the least anchoring; fig6: the quiescent run with the most anchoring below 1;
# fig7: Ekin(t) of every run, classified; fig3b: fragment sizes of the surging runs with the power-law fit.
# SLOPE_FIDELITY=paper runs the same table at the paper's a = 1 m into runs/slope_paper (about 40x the cost).
# A run stopped by the stability guard makes the batch end non-zero; the figures are still made (failed runs
# show as dashed lines in Fig. 7).
SLOPE_FIDELITY ?= default
SLOPE_DIR_default := $(RUNS)/slope
SLOPE_DIR_paper := $(RUNS)/slope_paper
SLOPE_ARGS_paper := a=1 'out=$(RUNS)/slope_paper/{description}'
SLOPE_DIR := $(SLOPE_DIR_$(SLOPE_FIDELITY))
SLOPE_PLOT = $(PY) analysis/slope_plots.py $(SLOPE_DIR) figdir=$(FIG)
SLOPE_PLOT_DEPS := $(call deps,analysis/slope_plots.py)
.PHONY: fig5 fig6 fig7 fig3b slope-sweep
slope-sweep: $(SLOPE_DIR)/.done
$(SLOPE_DIR)/.done: $(call deps,yade_scripts/slope.py engines/run/batch.py) data/slope_anchors.table data/calibration.json | setup
	-$(PY) -m engines.run.batch data/slope_anchors.table yade_scripts/slope.py jobs=2 $(SLOPE_ARGS_$(SLOPE_FIDELITY))
	touch $@
fig5: $(FIG)/fig5_surge.png
fig6: $(FIG)/fig6_quiescent.png
fig7: $(FIG)/fig7_kinetic_energy.png
fig3b: $(FIG)/fig3b_surge_fragments.png
$(FIG)/fig5_surge.png: $(SLOPE_DIR)/.done $(SLOPE_PLOT_DEPS)
	$(SLOPE_PLOT) only=fig5
$(FIG)/fig6_quiescent.png: $(SLOPE_DIR)/.done $(SLOPE_PLOT_DEPS)
	$(SLOPE_PLOT) only=fig6
$(FIG)/fig7_kinetic_energy.png: $(SLOPE_DIR)/.done $(SLOPE_PLOT_DEPS)
	$(SLOPE_PLOT) only=fig7
$(FIG)/fig3b_surge_fragments.png: $(SLOPE_DIR)/.done $(SLOPE_PLOT_DEPS)
	$(SLOPE_PLOT) only=fig3b
# ---- surge study (issue 19): P(surge | f) with more seeds, the phase of each run from its largest fragment,
# Fig. 3B's fit over s >= 2 with goodness of fit, the surge speed in m/day.  data/slope_seeds.table: seeds 3-5 at
# f = 0.2, 0.3, 0.4 and seeds 1-3 at f = 0.05 (12 runs of yade_scripts/slope.py, default resolution only; 3-12 min
# each, jobs=N to change the 2 at a time); with the default sweep's runs -> report/surge_study.md (+ .json) and
# $(FIG)/surge_probability.png (analysis/surge_probability.py, no YADE, about 1 min).  Not part of make figures.
SEEDS_DIR := $(RUNS)/slope_seeds
.PHONY: surge-study slope-seeds
slope-seeds: $(SEEDS_DIR)/.done
$(SEEDS_DIR)/.done: $(call deps,yade_scripts/slope.py engines/run/batch.py) data/slope_seeds.table data/calibration.json | setup
	-$(PY) -m engines.run.batch data/slope_seeds.table yade_scripts/slope.py jobs=$(or $(jobs),2)
	touch $@
surge-study: report/surge_study.md
report/surge_study.md: $(SLOPE_DIR_default)/.done $(SEEDS_DIR)/.done $(call deps,analysis/surge_probability.py)
	$(PY) analysis/surge_probability.py $(SLOPE_DIR_default) $(SEEDS_DIR) report=$@ figdir=$(FIG) \
	  $(if $(wildcard $(RUNS)/slope_long),long=$(RUNS)/slope_long)
# make slope-long: f = 0.1 seed 1 and f = 0.05 seed 1 continued from their t = 15 s checkpoints (copies in
# runs/slope_long; on the 1000 m bed the calved debris leaves the domain near 27 s, which stops a run), about
# 10 min each; reported by surge-study when present.
.PHONY: slope-long
slope-long: $(SLOPE_DIR_default)/.done $(SEEDS_DIR)/.done
	rm -rf $(RUNS)/slope_long/f0.1_s1 $(RUNS)/slope_long/f0.05_s1 && mkdir -p $(RUNS)/slope_long
	cp -a $(SLOPE_DIR_default)/f0.1_s1 $(SEEDS_DIR)/f0.05_s1 $(RUNS)/slope_long/
	-CI=1 $(PY) yade_scripts/slope.py out=$(RUNS)/slope_long/f0.1_s1 restart=1 t_end=30 anchor_fraction=0.1 seed=1 \
	  creep=1 'snapshots=[0,3.75,7.5,11.25,15,18.75,22.5,26.25]'
	-CI=1 $(PY) yade_scripts/slope.py out=$(RUNS)/slope_long/f0.05_s1 restart=1 t_end=26.25 anchor_fraction=0.05 \
	  seed=1 creep=1 'snapshots=[0,3.75,7.5,11.25,15,18.75,22.5]'

# ---- slope damping (issue 19): which damping holds the paper's end members (f = 0 surges, f = 1 stays put), and
# whether they hold across a.  data/slope_damping.table: 11 runs of yade_scripts/slope.py (the former calibrated
# D = 0.1, C' as a dashpot on the normal and on the whole relative velocity, the default C'-derived D at a = 2 and
# 1.67 m; 3-22 min each and 64 min two at a time, measured with a third run on the 2 cores), with the default sweep's f = 0 and f = 1 runs and, when
# present, make slope-damping-fine's a = 1.25 m run -> report/slope_damping.md (+ .json; analysis/slope_damping.py,
# no YADE).  make slope-damping-fine: data/slope_damping_fine.table, f = 0 at a = 1.25 m (50 min, measured the same way).
# Not part of make figures.
SLOPE_DAMPING_DIR := $(RUNS)/slope_damping
.PHONY: slope-damping
$(SLOPE_DAMPING_DIR)/.done: $(call deps,yade_scripts/slope.py engines/run/batch.py) data/slope_damping.table data/calibration.json | setup
	-$(PY) -m engines.run.batch data/slope_damping.table yade_scripts/slope.py jobs=$(or $(jobs),2)
	touch $@
slope-damping: report/slope_damping.md
report/slope_damping.md: $(SLOPE_DIR_default)/.done $(SLOPE_DAMPING_DIR)/.done $(wildcard $(SLOPE_DAMPING_DIR)_fine/.done) \
		$(call deps,analysis/slope_damping.py)
	$(PY) analysis/slope_damping.py $(SLOPE_DAMPING_DIR) $(SLOPE_DIR_default) \
	  $(if $(wildcard $(SLOPE_DAMPING_DIR)_fine/.done),$(SLOPE_DAMPING_DIR)_fine) report=$@
.PHONY: slope-damping-fine
slope-damping-fine: $(SLOPE_DAMPING_DIR)_fine/.done
$(SLOPE_DAMPING_DIR)_fine/.done: $(call deps,yade_scripts/slope.py engines/run/batch.py) data/slope_damping_fine.table data/calibration.json | setup
	-$(PY) -m engines.run.batch data/slope_damping_fine.table yade_scripts/slope.py jobs=1
	touch $@

# ---- results page (README status, report/results.md)
# make results: report/results.md, the README's status block and docs/parameters.md from the outputs of
# make figures in runs/ (and report/stability.csv, report/report_*.csv where present); no YADE, ~2 s.
# The prerequisites are the figures whose rules write the run folders and tables it reads; make figures does
# not depend on it.
.PHONY: results
results: $(FIG)/verification_elastic_brittle.png $(FIG)/glen_law.png $(FIG)/creep_K_study.png \
		$(FIG)/fig3a_fragments.png $(FIG)/fig4_spreading.png $(FIG)/fig3b_surge_fragments.png \
		$(FIG)/fig7_kinetic_energy.png analysis/results_page.py
	$(PY) analysis/results_page.py runs=$(RUNS) report=report out=report/results.md readme=README.md \
	  params=docs/parameters.md
# ---- end of results page
