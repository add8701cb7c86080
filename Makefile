# libmbd: one Makefile for the library, examples, tests and benchmarks.
#   make          library (static + shared), examples, the mbd tool
#   make demo     run the H-drive example           make test      run the test suite
#   make bench    run the benchmarks                make sanitize  tests under ASan + UBSan
#   make install  PREFIX=/usr/local                 make CC=clang  any of the above with clang
#   make DEV=1    any of the above with warnings as errors (CI and developers)
# Sources are found by wildcard: a new libmbd/src/*.c, tests/test_*.c or bench/bench_*.c
# needs no change here.

CC      ?= cc
PREFIX  ?= /usr/local
BUILD   ?= build
OPT     ?= -O2
CFLAGS  ?=
# -Werror only where we fix the warnings (CI, developers): a newer compiler's new warning must
# not break a user's build
DEV     ?=
WERROR   = $(if $(filter 1,$(DEV)),-Werror)
WARN     = -std=c11 -Wall -Wextra -pedantic -Wmissing-prototypes -Wshadow $(WERROR)
# flags of the dependencies from pkg-config where they ship a .pc file (Debian 12's
# SuiteSparse does not: its headers are in /usr/include/suitesparse)
PKG_CONFIG ?= pkg-config
pkg = $(shell $(PKG_CONFIG) $(1) cholmod 2>/dev/null || $(PKG_CONFIG) $(1) CHOLMOD 2>/dev/null || echo $(2))
CHOLMOD_CFLAGS := $(call pkg,--cflags,-I/usr/include/suitesparse)
CHOLMOD_LIBS   := $(call pkg,--libs,-lcholmod)
EXPAT_CFLAGS   := $(shell $(PKG_CONFIG) --cflags expat 2>/dev/null)
EXPAT_LIBS     := $(shell $(PKG_CONFIG) --libs expat 2>/dev/null || echo -lexpat)
CMOCKA_LIBS    := $(shell $(PKG_CONFIG) --libs cmocka 2>/dev/null || echo -lcmocka)
DEP_LIBS = $(EXPAT_LIBS) -lspqr $(CHOLMOD_LIBS) -lm
CPPFLAGS_ALL = -D_POSIX_C_SOURCE=200809L -Ilibmbd/include $(CHOLMOD_CFLAGS) $(EXPAT_CFLAGS) $(CPPFLAGS)
CFLAGS_ALL   = $(WARN) $(OPT) -fPIC $(CFLAGS)
LIBS     = $(DEP_LIBS) -pthread
VERSION  = 0.1.0

LIB_SRC  = $(sort $(wildcard libmbd/src/*.c))
LIB_OBJ  = $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
# example code shared with tests and benches: everything under examples/ but the main.c files
EX_SRC   = $(sort $(filter-out %/main.c,$(wildcard examples/*/*.c)))
EX_OBJ   = $(EX_SRC:%.c=$(BUILD)/obj/%.o)
EX_MAINS = $(sort $(wildcard examples/*/main.c))
EX_BIN   = $(patsubst examples/%/main.c,$(BUILD)/examples/%,$(EX_MAINS))
CLI_SRC  = $(sort $(wildcard libmbd/cli/*.c))
CLI_OBJ  = $(CLI_SRC:%.c=$(BUILD)/obj/%.o)
CLI_BIN  = $(if $(CLI_SRC),$(BUILD)/mbd)
# the tool's CSV reader, linked by the tests and the fuzz harness too
CSV_OBJ  = $(BUILD)/obj/libmbd/cli/csv.o $(BUILD)/obj/libmbd/cli/numfmt.o
TEST_SRC = $(sort $(wildcard tests/test_*.c))
TEST_BIN = $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
# the shared harness: tests/support (and any helper file beside the tests)
TEST_COMMON = $(sort $(wildcard tests/support/*.c) $(filter-out tests/test_%,$(wildcard tests/*.c)))
TEST_OBJ = $(TEST_COMMON:%.c=$(BUILD)/obj/%.o)
BENCH_SRC = $(sort $(wildcard bench/bench_*.c))
BENCH_BIN = $(BENCH_SRC:bench/%.c=$(BUILD)/bench/%)
BENCH_COMMON = $(sort $(filter-out bench/bench_%,$(wildcard bench/*.c)))

STATIC   = $(BUILD)/libmbd.a
SHARED   = $(BUILD)/libmbd.so.$(VERSION)
EXLIB    = $(BUILD)/libmbd_examples.a
DEPS     = sh libmbd/tools/ensure-deps.sh

.PHONY: all lib closed-form demo test check sanitize bench bench-run install uninstall clean deps deps-test
all: lib $(EX_BIN) $(CLI_BIN)
lib: deps $(STATIC) $(SHARED)

# one installer at a time: two apt-get runs (make -j) would collide on dpkg's lock
deps:
	@$(DEPS) build
deps-test: deps
	@$(DEPS) test

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -MMD -MP -c $< -o $@

$(EX_OBJ): CPPFLAGS_ALL += -Iexamples
# the closed form's derivatives are only the tests' reference: their long straight-line
# code is compiled without optimisation, which takes a second instead of half a minute
$(BUILD)/obj/examples/hdrive/hdrive_closed_form_derivatives.o: CFLAGS_ALL += -O0
$(BUILD)/obj/libmbd/cli/main.o: CPPFLAGS_ALL += -DMBD_CLI_VERSION='"$(VERSION)"'
# the library's scalar kernels are written to stay in registers; the SLP vectoriser packs
# their 3-vectors into pairs, then shuffles and spills them. Where vectors pay, kernels.h and
# kernels_trig.h write them out.
$(LIB_OBJ): CFLAGS_ALL += -fno-tree-slp-vectorize
# gcc's code hoisting moves the joint steps' address arithmetic ahead of their branches,
# where it outlives the registers of the loop and is spilled
NO_HOISTING := $(shell $(CC) -fno-code-hoisting -E -x c /dev/null >/dev/null 2>&1 && echo -fno-code-hoisting)
$(LIB_OBJ): CFLAGS_ALL += $(NO_HOISTING)
# the two kernel sets give the same bits where they share code only if neither fuses a * b + c
# into one FMA; gcc does not in C11 mode, clang does unless told (an OPT that sets it wins)
$(LIB_OBJ): CFLAGS_ALL += $(if $(findstring fp-contract,$(OPT)),,-ffp-contract=off)
# ABA's sets are held to 1e-12 of each other, not to the bit: its AVX2 set fuses
$(BUILD)/obj/libmbd/src/aba.o: CFLAGS_ALL += $(if $(findstring fp-contract,$(OPT)),,-ffp-contract=fast)
# so are the regressor's (tests/test_regressor.c), whose AVX2 set is mostly multiply-adds
$(BUILD)/obj/libmbd/src/regressor.o: CFLAGS_ALL += $(if $(findstring fp-contract,$(OPT)),,-ffp-contract=fast)
# libmbd.so exports what the public headers mark MBD_API and nothing else
$(LIB_OBJ): CFLAGS_ALL += -fvisibility=hidden

$(STATIC): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^
$(SHARED): $(LIB_OBJ)
	$(CC) -shared -Wl,-soname,libmbd.so.0 $(CFLAGS_ALL) $^ -o $@ $(LIBS)
	ln -sf libmbd.so.$(VERSION) $(BUILD)/libmbd.so.0
	ln -sf libmbd.so.$(VERSION) $(BUILD)/libmbd.so
$(EXLIB): $(EX_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/examples/%: examples/%/main.c $(EXLIB) $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Iexamples $(CFLAGS_ALL) $< $(EXLIB) $(STATIC) $(LIBS) -o $@
$(BUILD)/mbd: $(CLI_OBJ) $(STATIC)
	$(CC) $(CFLAGS_ALL) $(CLI_OBJ) $(STATIC) $(LIBS) -o $@
$(TEST_OBJ): CPPFLAGS_ALL += -Iexamples -Itests -Itests/support
$(BUILD)/tests/%: tests/%.c $(TEST_OBJ) $(wildcard tests/support/*.h) $(EXLIB) $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Iexamples -Itests -Itests/support $(CFLAGS_ALL) $< $(TEST_OBJ) $(TEST_LINK) $(EXLIB) $(STATIC) $(TEST_LDFLAGS) $(CMOCKA_LIBS) $(LIBS) -o $@
# the sparse-path test counts the library's calls into CHOLMOD through wrappers of its own
$(BUILD)/tests/test_sparse_cholmod: private TEST_LDFLAGS = -Wl,--wrap=cholmod_factorize \
  -Wl,--wrap=cholmod_solve -Wl,--wrap=cholmod_solve2
# the exports test reads the symbol table of the shared library this build made
$(BUILD)/tests/test_exports: private CPPFLAGS_ALL += -DMBD_SHARED_LIB='"$(BUILD)/libmbd.so"'
$(BUILD)/tests/test_exports: $(SHARED)
# the toolkit docs test compiles api.md's programs against this build's library
$(BUILD)/tests/test_toolkit_docs: private CPPFLAGS_ALL += -DMBD_BUILD_DIR='"$(BUILD)"'
$(BUILD)/bench/%: bench/%.c $(BENCH_COMMON) $(EXLIB) $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Iexamples -Ibench $(CFLAGS_ALL) $< $(BENCH_COMMON) $(BENCH_LINK) $(EXLIB) $(STATIC) $(LIBS) -o $@
# bench_mujoco builds as a stub where MuJoCo's header is missing: a stamp that changes when
# the header comes or goes rebuilds it (the package's files keep their old dates)
MUJOCO_H := $(wildcard /usr/include/mujoco/mujoco.h)
$(BUILD)/bench/mujoco-header.stamp: FORCE
	@mkdir -p $(dir $@)
	@echo '$(MUJOCO_H)' | cmp -s - $@ || echo '$(MUJOCO_H)' > $@
$(BUILD)/bench/bench_mujoco: $(BUILD)/bench/mujoco-header.stamp
FORCE:

# regenerate the H-drive's closed form from the paper's equations (needs SymPy, ~1.5 min)
closed-form:
	@$(DEPS) closed-form
	python3 examples/hdrive/gen_closed_form.py examples/hdrive/hdrive_closed_form.c \
	  examples/hdrive/hdrive_closed_form_derivatives.c

demo: lib $(EX_BIN)
	@$(DEPS) demo
	$(BUILD)/examples/hdrive

# every test binary runs, with the kernels this CPU picks and again with the portable ones
# (the same where the CPU has no AVX2); the target fails if any failed
test: deps-test lib $(EX_BIN) $(TEST_BIN) $(CLI_BIN)
	@fail=0; for k in auto portable; do for t in $(TEST_BIN); do \
	  echo "== $$t (kernels: $$k)"; MBD_KERNELS=$$k MBD_BUILD=$(BUILD) $$t || \
	  { fail=1; failed="$$failed $$t($$k)"; }; done; done; \
	  if [ $$fail = 0 ]; then echo "all tests passed"; else echo "SOME TESTS FAILED:$$failed"; exit 1; fi
	@$(if $(filter /usr/bin/python3,$(PYTHON)),$(DEPS) python-test || true;) $(MAKE) --no-print-directory python-test
check: test

# SAN_ARCH=-march=x86-64-v3 checks the AVX2 kernels too (in build-san-x86-64-v3)
sanitize:
	$(MAKE) test BUILD=build-san$(patsubst -march=%,-%,$(SAN_ARCH)) \
	  OPT="-O1 -g $(SAN_ARCH) -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all" \
	  LIBS="-fsanitize=address,undefined $(DEP_LIBS)"

# benchmarks build in their own folder with the flags a user tuning for speed would pick
# (x86-64-v3 = AVX2 + FMA, which valgrind can still run for instruction counts)
BENCH_OPT ?= -O3 $(if $(filter x86_64,$(shell uname -m)),-march=x86-64-v3,-march=native) -ffp-contract=fast
bench:
	@$(DEPS) bench
	@$(MAKE) --no-print-directory BUILD=$(BUILD)/native OPT="$(BENCH_OPT)" bench-run
	@sh bench/instructions.sh $(BUILD)/bench/instructions.csv
bench-run: lib $(BENCH_BIN) $(CLI_BIN)
	@for b in $(BENCH_BIN); do echo "== $$b"; MBD_BUILD=$(BUILD) $$b || exit 1; done
	@if command -v gnuplot >/dev/null; then gnuplot -e "dir='$(BUILD)/bench'" bench/scaling.gp 2>/dev/null && \
	  echo "plots: $(BUILD)/bench/scaling_chain.png $(BUILD)/bench/scaling_tree.png $(BUILD)/bench/scaling_ratio.png"; fi

install: lib $(CLI_BIN)
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 libmbd/include/*.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(STATIC) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(SHARED) $(DESTDIR)$(PREFIX)/lib/
	ln -sf libmbd.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/libmbd.so.0
	ln -sf libmbd.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/libmbd.so
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|$(VERSION)|' libmbd/tools/libmbd.pc.in \
	  > $(DESTDIR)$(PREFIX)/lib/pkgconfig/libmbd.pc
	$(if $(CLI_BIN),install -m 755 $(CLI_BIN) $(DESTDIR)$(PREFIX)/bin/mbd)
	install -d $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/doc/libmbd/img
	install -m 644 libmbd/cli/mbd.1 $(DESTDIR)$(PREFIX)/share/man/man1/mbd.1
	install -m 644 docs/*.md $(DESTDIR)$(PREFIX)/share/doc/libmbd/
	$(if $(wildcard docs/img/*),install -m 644 docs/img/* $(DESTDIR)$(PREFIX)/share/doc/libmbd/img/)
uninstall:
	rm -f $(DESTDIR)$(PREFIX)/include/mbd*.h $(DESTDIR)$(PREFIX)/lib/libmbd.* \
	  $(DESTDIR)$(PREFIX)/lib/pkgconfig/libmbd.pc $(DESTDIR)$(PREFIX)/bin/mbd \
	  $(DESTDIR)$(PREFIX)/share/man/man1/mbd.1
	rm -rf $(DESTDIR)$(PREFIX)/share/doc/libmbd
clean:
	rm -rf build build-san build-san-x86-64-v3 build-clang build-avx2

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)

# reliability (issue 8)
#   make fuzz        libFuzzer + ASan + UBSan (clang) on the URDF loader, the mbd tool's CSV
#                    reader and random model-building programs, FUZZ_SECONDS each (default 60);
#                    binaries, grown corpora, logs and crashes under build-fuzz/
#   make fuzz-smoke  the same for 30,000 runs each with a fixed seed (CI)
#   make valgrind    the test suite under valgrind memcheck (the mbd tool and the example
#                    programs the tests start run under valgrind too), in build-valgrind/
#   make tsan        tests/test_threads.c and test_batch.c (pools) under ThreadSanitizer (clang), in build-tsan/
# docs/reliability.md says what each checks and what was found.
.PHONY: fuzz fuzz-smoke fuzz-bins fuzz-link valgrind valgrind-run tsan
FUZZ_SECONDS ?= 60
FUZZ_LIMIT ?= -max_total_time=$(FUZZ_SECONDS)
FUZZ_NAMES = urdf csv build
FUZZ_SAN = -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

fuzz: fuzz-bins
	@mkdir -p build-fuzz/crashes
	@for n in $(FUZZ_NAMES); do \
	  mkdir -p build-fuzz/corpus_$$n; \
	  echo "== fuzz_$$n, $(FUZZ_LIMIT) (log: build-fuzz/fuzz_$$n.log)"; \
	  if build-fuzz/fuzz/fuzz_$$n $(FUZZ_LIMIT) -timeout=10 -rss_limit_mb=2048 \
	      -print_final_stats=1 -artifact_prefix=build-fuzz/crashes/$$n- \
	      $$(test -f tests/fuzz/$$n.dict && echo -dict=tests/fuzz/$$n.dict) \
	      build-fuzz/corpus_$$n tests/fuzz/corpus_$$n >build-fuzz/fuzz_$$n.log 2>&1; then \
	    grep -E 'stat::number_of_executed_units|cov: ' build-fuzz/fuzz_$$n.log | tail -2; \
	  else \
	    tail -40 build-fuzz/fuzz_$$n.log; \
	    echo "fuzz_$$n: FAILED; the input is in build-fuzz/crashes/ (add it to tests/fuzz/regressions/$$n/)"; \
	    exit 1; \
	  fi; \
	done
# CI's smoke run is reproducible: a fixed seed and a fixed number of runs, not a time
fuzz-smoke:
	@$(MAKE) --no-print-directory fuzz FUZZ_LIMIT="-seed=1 -runs=30000"
# the library with coverage instrumentation for libFuzzer, the harnesses linked with its main
fuzz-bins:
	@$(DEPS) fuzz
	@$(MAKE) --no-print-directory BUILD=build-fuzz CC=clang \
	  OPT="-O1 -g -fsanitize=fuzzer-no-link $(FUZZ_SAN)" fuzz-link
fuzz-link: $(STATIC) $(FUZZ_NAMES:%=$(BUILD)/fuzz/fuzz_%)
$(BUILD)/fuzz/fuzz_%: tests/fuzz/fuzz_%.c $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(WARN) -O1 -g -fsanitize=fuzzer $(FUZZ_SAN) $< \
	  $(if $(filter csv,$*),$(CSV_OBJ)) $(STATIC) $(LIBS) -o $@
$(BUILD)/fuzz/fuzz_csv: $(CSV_OBJ)

# Tests run under memcheck; MBD_BUILD points them at wrappers that start the mbd tool and the
# examples under memcheck as well, each process logging to build-valgrind/vg/logs/ (a
# non-empty log is a failure). The long chain is shortened: memcheck is ~30x slower.
VALGRIND = valgrind -q --error-exitcode=1 --leak-check=full
valgrind:
	@$(DEPS) valgrind
	@$(MAKE) --no-print-directory BUILD=build-valgrind OPT="-O1 -g" valgrind-run
valgrind-run: deps-test lib $(EX_BIN) $(TEST_BIN) $(CLI_BIN)
	@rm -rf $(BUILD)/vg && mkdir -p $(BUILD)/vg/examples $(BUILD)/vg/logs
	@for p in $(CLI_BIN:$(BUILD)/%=%) $(EX_BIN:$(BUILD)/%=%); do \
	  { echo '#!/bin/sh'; \
	    echo "exec valgrind -q --error-exitcode=99 --leak-check=full --log-file=$(CURDIR)/$(BUILD)/vg/logs/$$(basename $$p).%p.log $(CURDIR)/$(BUILD)/$$p \"\$$@\""; \
	  } >$(BUILD)/vg/$$p; chmod +x $(BUILD)/vg/$$p; done
	@fail=0; for t in $(TEST_BIN); do echo "== valgrind $$t"; \
	  MBD_BUILD=$(BUILD)/vg MBD_CHAIN_BODIES=2000 MBD_TEST_SHORT=1 $(VALGRIND) $$t || fail=1; done; \
	  for l in $(BUILD)/vg/logs/*.log; do \
	    if [ -s "$$l" ]; then echo "== memcheck errors in a child process: $$l"; cat "$$l"; fail=1; fi; \
	  done; \
	  if [ $$fail = 0 ]; then echo "valgrind: all tests clean"; else echo "valgrind: FAILED"; exit 1; fi

tsan:
	@$(DEPS) fuzz
	@$(MAKE) --no-print-directory BUILD=build-tsan CC=clang OPT="-O1 -g -fsanitize=thread" \
	  LIBS="-fsanitize=thread $(DEP_LIBS)" build-tsan/tests/test_threads build-tsan/tests/test_batch
	TSAN_OPTIONS="halt_on_error=1 exitcode=66" build-tsan/tests/test_threads
	TSAN_OPTIONS="halt_on_error=1 exitcode=66" build-tsan/tests/test_batch
.PHONY: clean-reliability
clean: clean-reliability
clean-reliability:
	rm -rf build-fuzz build-valgrind build-tsan
# the regression replay links the three harnesses (each entry point renamed) and the tool's
# CSV reader
FUZZ_REPLAY_OBJ = $(FUZZ_NAMES:%=$(BUILD)/obj/tests/fuzz/replay_%.o)
$(BUILD)/obj/tests/fuzz/replay_%.o: tests/fuzz/fuzz_%.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -DLLVMFuzzerTestOneInput=fuzz_$*_one $(CFLAGS_ALL) -MMD -MP -c $< -o $@
$(BUILD)/tests/test_fuzz_regressions: $(FUZZ_REPLAY_OBJ) $(CSV_OBJ)
$(BUILD)/tests/test_fuzz_regressions: private TEST_LINK += $(FUZZ_REPLAY_OBJ) $(CSV_OBJ)
# the tool's number conversions, timed against the library with the tool itself
$(BUILD)/bench/bench_cli: $(CSV_OBJ)
$(BUILD)/bench/bench_cli: private BENCH_LINK += $(CSV_OBJ)
# the tool's number conversions, tested on their own
$(BUILD)/tests/test_numfmt: $(CSV_OBJ)
$(BUILD)/tests/test_numfmt: private TEST_LINK += $(CSV_OBJ)

# Python package (python/, docs/python.md)
#   make python         the extension and the package in $(BUILD)/python/mbd
#                       (use it with PYTHONPATH=$(BUILD)/python)
#   make python-test    its pytest suite (make test runs it when PYTHON has numpy and pytest)
#   make python-bench   per-call overhead and batch speed against the C calls
#   make python-install the package into PYTHON's site directory under PREFIX
# PYTHON is the interpreter the extension is built for: Debian's, where it exists.
PYTHON ?= $(if $(wildcard /usr/bin/python3),/usr/bin/python3,python3)
PY_BUILD = $(BUILD)/python
PY_FILES = $(sort $(wildcard python/mbd/*.py))
PY_OUT   = $(PY_FILES:python/%=$(PY_BUILD)/%)
PY_FLAGS = $$($(PYTHON) -c 'import sysconfig, numpy; print("-isystem", sysconfig.get_paths()["include"], "-isystem", numpy.get_include())')
# under the sanitizers the interpreter loads their runtimes first
PY_SAN_RUN = $(if $(findstring -fsanitize,$(OPT)),LD_PRELOAD="$$($(CC) -print-file-name=libasan.so) $$($(CC) -print-file-name=libubsan.so)" ASAN_OPTIONS=detect_leaks=0)
.PHONY: python python-test python-bench python-install
python: lib $(PY_BUILD)/mbd/_core.so $(PY_OUT)
$(PY_BUILD)/python.stamp: FORCE
	@mkdir -p $(dir $@)
	@echo '$(PYTHON) $(CC) $(OPT)' | cmp -s - $@ || echo '$(PYTHON) $(CC) $(OPT)' > $@
$(PY_BUILD)/mbd/_core.so: python/mbd/_core.c $(wildcard python/mbd/*.h) $(STATIC) $(PY_BUILD)/python.stamp
	@$(if $(filter /usr/bin/python3,$(PYTHON)),$(DEPS) python)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(PY_FLAGS) $(CFLAGS_ALL) -shared -Wl,--exclude-libs,ALL $< $(STATIC) $(LIBS) -o $@
$(PY_BUILD)/mbd/%.py: python/mbd/%.py
	@mkdir -p $(dir $@)
	cp $< $@
# the tests' reference: the same library called from C, results printed exactly
$(PY_BUILD)/cref: python/tests/cref.c $(EXLIB) $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Iexamples $(CFLAGS_ALL) $< $(EXLIB) $(STATIC) $(LIBS) -o $@
python-test:
	@if $(PYTHON) -c 'import numpy, pytest' 2>/dev/null; then \
	  $(MAKE) --no-print-directory python $(PY_BUILD)/cref $(CLI_BIN) $(BUILD)/examples/hdrive && \
	  echo "== pytest python/tests ($(PYTHON))" && \
	  MBD_BUILD=$(BUILD) PYTHONPATH=$(PY_BUILD) $(PY_SAN_RUN) $(PYTHON) -m pytest -q -p no:cacheprovider python/tests; \
	else echo "python tests skipped: $(PYTHON) lacks numpy or pytest (sh libmbd/tools/ensure-deps.sh python-test)"; fi
python-bench: python
	PYTHONPATH=$(PY_BUILD) $(PYTHON) python/bench/bench_python.py
python-install: python
	@site=$$($(PYTHON) -c 'import sys; print("$(PREFIX)/lib/python%d.%d/dist-packages" % sys.version_info[:2])'); \
	  install -d $(DESTDIR)$$site/mbd && install -m 644 $(PY_OUT) $(DESTDIR)$$site/mbd/ && \
	  install -m 755 $(PY_BUILD)/mbd/_core.so $(DESTDIR)$$site/mbd/ && echo "installed mbd in $(DESTDIR)$$site"
