# tsimoa build. `make` builds bin/; `make check` installs what is missing,
# builds and runs every test; `make demo` is the main job; see README.md.
#
# Layout: every .c under base/ model/ num/ core/ proto/ worker/ server/ client/ goes into one
# static library, except the three program entry points (*/main.c). Unit
# tests are tests/unit/test_*.c, one cmocka binary each; integration tests
# are tests/integration/*.sh, run against the built programs.
#
# SAN=1 builds everything with AddressSanitizer and UBSan into build/san/.

PREFIX  ?= /usr/local
DESTDIR ?=
CC      ?= gcc
# installed configuration: /etc for PREFIX=/usr, else PREFIX/etc
SYSCONFDIR ?= $(if $(filter /usr,$(PREFIX)),/etc,$(PREFIX)/etc)
UNITDIR ?= $(if $(filter /usr,$(PREFIX)),/lib/systemd/system,$(PREFIX)/lib/systemd/system)
DATADIR := $(PREFIX)/share/tsimoa

ifeq ($(SAN),1)
BUILD   := build/san
SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
OPT     := -O1
else
BUILD   := build/rel
SANFLAGS :=
OPT     := -O2
endif
# BUILDDIR=DIR builds elsewhere (make deb builds with PREFIX=/usr there, so
# the compiled-in model directory is the installed one)
ifneq ($(BUILDDIR),)
BUILD   := $(BUILDDIR)
endif
BIN     := $(BUILD)/bin

PKGS    := libzmq libcjson sqlite3 gsl nettle
PKG_CFLAGS := $(shell pkg-config --cflags $(PKGS) cmocka 2>/dev/null)
PKG_LIBS   := $(shell pkg-config --libs $(PKGS) 2>/dev/null)
TEST_LIBS  := $(shell pkg-config --libs cmocka 2>/dev/null)

CFLAGS  ?= $(OPT) -g
CFLAGS  += -std=c11 -Wall -Wextra -Werror -D_GNU_SOURCE -I. $(PKG_CFLAGS) $(SANFLAGS) -MMD -MP
LDFLAGS += $(SANFLAGS)
LDLIBS  += $(PKG_LIBS) -lglpk -ldl -lm

VERSION := $(shell cat VERSION 2>/dev/null || echo 0.0.0)
CFLAGS  += -DTSIMOA_VERSION='"$(VERSION)"'
# the installed model directory, the default model path (model/registry.h)
MODEL_DIR := $(PREFIX)/share/tsimoa/models
CFLAGS  += -DTSIMOA_MODEL_DIR='"$(MODEL_DIR)"'

MAINS   := client/main.c server/main.c worker/main.c
LIB_SRC := $(filter-out $(MAINS),$(wildcard base/*.c model/*.c num/*.c core/*.c proto/*.c worker/*.c server/*.c client/*.c))
LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/%.o)
LIB     := $(BUILD)/libtsimoa.a

PROGS   := $(BIN)/tsimoa $(BIN)/tsimoa-broker $(BIN)/tsimoa-worker
# Example plug-in models (conf/models/NAME.c -> NAME.so next to NAME.json),
# built as a user would build one: against include/tsimoa/model.h only,
# without sanitizers whatever SAN says.
PLUGIN_SRC := $(wildcard conf/models/*.c)
PLUGINS := $(PLUGIN_SRC:%.c=%.so)
UNIT_SRC := $(wildcard tests/unit/test_*.c)
UNIT_BIN := $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/%)
# bench/bench_util.c is the programs' shared helpers, linked into each
BENCH_SRC := $(filter-out bench/bench_util.c,$(wildcard bench/*.c))
BENCH_BIN := $(BENCH_SRC:bench/%.c=$(BUILD)/bench/%)
# Test tools (tests/tools/*.c: the hostile-message generator, the status
# load client), built with the tests once the protocol and study modules exist.
TOOL_SRC := $(if $(wildcard proto/proto.h),$(if $(wildcard core/study.h),$(wildcard tests/tools/*.c)))
TOOL_BIN := $(TOOL_SRC:tests/tools/%.c=$(BUILD)/tests/tools/%)
# helpers the tools share (tests/tools/lib/*.c), linked into each tool
TOOL_LIB_SRC := $(if $(TOOL_SRC),$(wildcard tests/tools/lib/*.c))
TOOL_LIB_OBJ := $(TOOL_LIB_SRC:%.c=$(BUILD)/%.o)
# LD_PRELOAD shims for fault tests (tests/preload/*.c: failing disk writes),
# plain shared objects without sanitizers whatever SAN says.
PRELOAD_SRC := $(wildcard tests/preload/*.c)
PRELOAD_BIN := $(PRELOAD_SRC:tests/preload/%.c=$(BUILD)/tests/preload/%.so)
# the generator of the stored difference schemes (make diffschemes)
DS_GEN := $(BUILD)/scripts/find-diffscheme

# libFuzzer harnesses fuzz/fuzz_NAME.c (clang, always ASan+UBSan,
# whatever SAN says) into build/fuzz/: the library is compiled again with coverage
# instrumentation. A harness whose module is not in the tree yet is left
# out. `make check` builds them and runs each a few seconds
# (tests/integration/fuzz_short.sh); `make fuzz` runs the long campaign
# (FUZZ_RUNS executions each); `make fuzz-merge` adds the inputs found
# that reach new code to the corpus kept in the tree (fuzz/corpus/NAME).
FUZZ_CC   ?= clang
FUZZ_DIR  := build/fuzz
FUZZ_RUNS ?= 10000000
FUZZ_SAN  := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
FUZZ_CFLAGS := -O1 -g -std=c11 -Wall -Wextra -D_GNU_SOURCE -I. $(PKG_CFLAGS) $(FUZZ_SAN) \
	-fsanitize=fuzzer-no-link -DTSIMOA_VERSION='"$(VERSION)"' -DTSIMOA_MODEL_DIR='"$(MODEL_DIR)"' -MMD -MP
FUZZ_SRC  := fuzz/fuzz_keys.c $(if $(wildcard proto/proto.h),fuzz/fuzz_proto.c) \
	$(if $(wildcard core/study.h),fuzz/fuzz_study.c)
FUZZ_BIN  := $(FUZZ_SRC:fuzz/%.c=$(FUZZ_DIR)/%)
FUZZ_LIB_OBJ := $(LIB_SRC:%.c=$(FUZZ_DIR)/%.o)
HAVE_FUZZ := $(shell command -v $(FUZZ_CC) >/dev/null 2>&1 && \
	ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 && echo 1)

.PHONY: all tests check check-long demo bench install clean deps links fuzz fuzz-build fuzz-merge diffschemes layers check-tests deb fidelity

# keep the test and bench objects (make would delete them as intermediates)
.SECONDARY:

all: $(PROGS) $(PLUGINS) links

# bin/ always points at the last build's programs, so README commands work.
links: $(PROGS)
	@mkdir -p bin
	@for p in $(PROGS); do ln -sf ../$$p bin/$$(basename $$p); done

tests: $(UNIT_BIN) $(PROGS) $(PLUGINS) $(TOOL_BIN) $(PRELOAD_BIN) $(DS_GEN) $(if $(HAVE_FUZZ),$(FUZZ_BIN))

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(BIN)/tsimoa: $(BUILD)/client/main.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@
$(BIN)/tsimoa-broker: $(BUILD)/server/main.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@
$(BIN)/tsimoa-worker: $(BUILD)/worker/main.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@

$(BUILD)/tests/%: $(BUILD)/tests/unit/%.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) $(TEST_LIBS) -o $@

$(BUILD)/tests/tools/%: $(BUILD)/tests/tools/%.o $(TOOL_LIB_OBJ) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@

conf/models/%.so: conf/models/%.c include/tsimoa/model.h
	$(CC) -std=c11 -Wall -Wextra -Werror -D_GNU_SOURCE -O2 -fPIC -shared -Iinclude $< -lm -o $@

$(BUILD)/tests/preload/%.so: tests/preload/%.c
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -Wall -Wextra -Werror -D_GNU_SOURCE -O2 -fPIC -shared $< -ldl -o $@

# The difference schemes num/oa.c keeps as data (num/oa_ds.inc), found by
# an exhaustive search: `make diffschemes` regenerates the file (a few
# seconds); tests/integration/diffschemes.sh checks it equals the output.
$(DS_GEN): scripts/find-diffscheme.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(LDFLAGS) $< -o $@

# the include check: each top folder one layer, includes only point down
# (scripts/check-layers; tests/integration/layers.sh runs it in make check)
layers:
	@scripts/check-layers .

# the shell tests' check lines: no && or || left outside a check, no bare cmp -s
# (scripts/check-tests; tests/integration/check_tests.sh runs it in make check)
check-tests:
	@scripts/check-tests

diffschemes: $(DS_GEN)
	scripts/diffschemes $(DS_GEN) >num/oa_ds.inc.tmp && mv num/oa_ds.inc.tmp num/oa_ds.inc

$(BUILD)/bench/%: $(BUILD)/bench/%.o $(BUILD)/bench/bench_util.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@

$(FUZZ_DIR)/%.o: %.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -c $< -o $@

$(FUZZ_DIR)/libtsimoa.a: $(FUZZ_LIB_OBJ)
	rm -f $@ && ar rcs $@ $^

$(FUZZ_DIR)/fuzz_%: $(FUZZ_DIR)/fuzz/fuzz_%.o $(FUZZ_DIR)/libtsimoa.a
	$(FUZZ_CC) $(FUZZ_SAN) -fsanitize=fuzzer $^ $(PKG_LIBS) -lglpk -ldl -lm -o $@

fuzz-build: $(FUZZ_BIN)

.SECONDARY: $(FUZZ_SRC:%.c=$(FUZZ_DIR)/%.o) $(TOOL_SRC:%.c=$(BUILD)/%.o) $(TOOL_LIB_OBJ)

fuzz: deps
	@$(MAKE) --no-print-directory fuzz-build
	@FUZZ_RUNS=$(FUZZ_RUNS) FUZZ_ONLY=$(FUZZ_ONLY) scripts/fuzz $(FUZZ_DIR) long

fuzz-merge: fuzz-build
	@scripts/fuzz $(FUZZ_DIR) merge

deps:
	@scripts/install-deps

# check: install what is missing, then build and test in a fresh make so
# that pkg-config sees the newly installed packages.
check: deps
	@$(MAKE) --no-print-directory tests SAN=$(SAN)
	@scripts/run-tests $(BUILD) short

check-long: deps
	@$(MAKE) --no-print-directory tests SAN=$(SAN)
	@scripts/run-tests $(BUILD) long

demo: deps
	@$(MAKE) --no-print-directory all
	@scripts/demo $(BIN)

# the benchmarks use the test tools too (bench/load_status.sh runs
# tests/tools/statusload), so a fresh clone's `make bench` builds them.
bench: deps
	@$(MAKE) --no-print-directory all $(BENCH_BIN) $(TOOL_BIN)
	@scripts/bench $(BUILD)

# install: programs, the model header, man pages, PREFIX/share/tsimoa
# (studies, examples, example models, the manual), the configuration in
# SYSCONFDIR/tsimoa (kept if already there) and the systemd units with
# their paths pointing at what was installed.
install: $(PROGS)
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/man/man8
	install -m 755 $(PROGS) $(DESTDIR)$(PREFIX)/bin/
	for m in docs/man/*.1; do [ -f "$$m" ] && install -m 644 "$$m" $(DESTDIR)$(PREFIX)/share/man/man1/ || true; done
	for m in docs/man/*.8; do [ -f "$$m" ] && install -m 644 "$$m" $(DESTDIR)$(PREFIX)/share/man/man8/ || true; done
	install -d $(DESTDIR)$(PREFIX)/include/tsimoa $(DESTDIR)$(MODEL_DIR)
	install -m 644 include/tsimoa/model.h $(DESTDIR)$(PREFIX)/include/tsimoa/
	for f in conf/models/*; do case "$$f" in *.c) ;; *.json) install -m 644 "$$f" $(DESTDIR)$(MODEL_DIR)/ ;; *) install -m 755 "$$f" $(DESTDIR)$(MODEL_DIR)/ ;; esac; done
	install -d $(DESTDIR)$(DATADIR)/studies $(DESTDIR)$(DATADIR)/examples $(DESTDIR)$(DATADIR)/docs
	install -m 644 conf/studies/*.json $(DESTDIR)$(DATADIR)/studies/
	install -m 644 conf/examples/*.csv conf/examples/*.json $(DESTDIR)$(DATADIR)/examples/
	install -m 644 README.md BENCHMARKS.md docs/*.md $(DESTDIR)$(DATADIR)/docs/
	install -d $(DESTDIR)$(SYSCONFDIR)/tsimoa
	for c in broker worker; do t=$(DESTDIR)$(SYSCONFDIR)/tsimoa/$$c.conf; \
	    if [ -e "$$t" ]; then echo "kept $$t (the new one is conf/$$c.conf)"; \
	    else sed -e 's|/etc/tsimoa/|$(SYSCONFDIR)/tsimoa/|g' -e 's|/usr/local/|$(PREFIX)/|g' conf/$$c.conf >"$$t" && chmod 644 "$$t"; fi; done
	install -d $(DESTDIR)$(UNITDIR)
	for u in conf/systemd/*.service; do sed -e 's|/usr/local/|$(PREFIX)/|g' -e 's|/etc/tsimoa/|$(SYSCONFDIR)/tsimoa/|g' "$$u" >$(DESTDIR)$(UNITDIR)/$$(basename "$$u") && chmod 644 $(DESTDIR)$(UNITDIR)/$$(basename "$$u"); done

# fidelity: run the report's studies through a broker and two workers and
# write docs/FIDELITY.md, the report's numbers beside tsimoa's (scripts/fidelity)
fidelity: deps
	@$(MAKE) --no-print-directory all
	@scripts/fidelity $(BIN) docs/FIDELITY.md

# deb: a Debian package (dpkg-deb) of an install with PREFIX=/usr, built in
# build/deb/ (scripts/mkdeb: dependencies, conffiles, the tsimoa system
# user); writes build/tsimoa_VERSION_ARCH.deb
deb:
	rm -rf build/deb/root
	@$(MAKE) --no-print-directory install BUILDDIR=build/deb/build PREFIX=/usr DESTDIR=$(CURDIR)/build/deb/root >/dev/null
	scripts/mkdeb build/deb/root $(VERSION) build

clean:
	rm -rf build bin $(PLUGINS)

-include $(LIB_OBJ:.o=.d) $(BUILD)/client/main.d $(BUILD)/server/main.d $(BUILD)/worker/main.d
-include $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/unit/%.d) $(BENCH_SRC:bench/%.c=$(BUILD)/bench/%.d) $(BUILD)/bench/bench_util.d
-include $(FUZZ_LIB_OBJ:.o=.d) $(FUZZ_SRC:%.c=$(FUZZ_DIR)/%.d) $(TOOL_SRC:%.c=$(BUILD)/%.d) $(TOOL_LIB_SRC:%.c=$(BUILD)/%.d)
