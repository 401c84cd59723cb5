# tsimoa build. `make` builds bin/; `make check` installs what is missing,
# builds and runs every test; `make demo` is the main job; see README.md.
#
# Layout: every .c under core/ proto/ worker/ server/ client/ goes into one
# static library, except the three program entry points (*/main.c). Unit
# tests are tests/unit/test_*.c, one cmocka binary each; integration tests
# are tests/integration/*.sh, run against the built programs.
#
# SAN=1 builds everything with AddressSanitizer and UBSan into build/san/.

PREFIX  ?= /usr/local
DESTDIR ?=
CC      ?= gcc

ifeq ($(SAN),1)
BUILD   := build/san
SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
OPT     := -O1
else
BUILD   := build/rel
SANFLAGS :=
OPT     := -O2
endif
BIN     := $(BUILD)/bin

PKGS    := libzmq libcjson sqlite3 gsl
PKG_CFLAGS := $(shell pkg-config --cflags $(PKGS) cmocka 2>/dev/null)
PKG_LIBS   := $(shell pkg-config --libs $(PKGS) 2>/dev/null)
TEST_LIBS  := $(shell pkg-config --libs cmocka 2>/dev/null)

CFLAGS  ?= $(OPT) -g
CFLAGS  += -std=c11 -Wall -Wextra -Werror -D_GNU_SOURCE -I. $(PKG_CFLAGS) $(SANFLAGS) -MMD -MP
LDFLAGS += $(SANFLAGS)
LDLIBS  += $(PKG_LIBS) -lglpk -lm

VERSION := $(shell cat VERSION 2>/dev/null || echo 0.0.0)
CFLAGS  += -DTSIMOA_VERSION='"$(VERSION)"'

MAINS   := client/main.c server/main.c worker/main.c
LIB_SRC := $(filter-out $(MAINS),$(wildcard core/*.c proto/*.c worker/*.c server/*.c client/*.c))
LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/%.o)
LIB     := $(BUILD)/libtsimoa.a

PROGS   := $(BIN)/tsimoa $(BIN)/tsimoa-broker $(BIN)/tsimoa-worker
UNIT_SRC := $(wildcard tests/unit/test_*.c)
UNIT_BIN := $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/%)
BENCH_SRC := $(wildcard bench/*.c)
BENCH_BIN := $(BENCH_SRC:bench/%.c=$(BUILD)/bench/%)

.PHONY: all tests check check-long demo bench install clean deps links

# keep the test and bench objects (make would delete them as intermediates)
.SECONDARY:

all: $(PROGS) links

# bin/ always points at the last build's programs, so README commands work.
links: $(PROGS)
	@mkdir -p bin
	@for p in $(PROGS); do ln -sf ../$$p bin/$$(basename $$p); done

tests: $(UNIT_BIN) $(PROGS)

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

$(BUILD)/bench/%: $(BUILD)/bench/%.o $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@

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

bench: deps
	@$(MAKE) --no-print-directory all $(BENCH_BIN)
	@scripts/bench $(BUILD)

install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/man/man8
	install -m 755 $(PROGS) $(DESTDIR)$(PREFIX)/bin/
	for m in docs/man/*.1; do [ -f "$$m" ] && install -m 644 "$$m" $(DESTDIR)$(PREFIX)/share/man/man1/ || true; done
	for m in docs/man/*.8; do [ -f "$$m" ] && install -m 644 "$$m" $(DESTDIR)$(PREFIX)/share/man/man8/ || true; done

clean:
	rm -rf build bin

-include $(LIB_OBJ:.o=.d) $(BUILD)/client/main.d $(BUILD)/server/main.d $(BUILD)/worker/main.d
-include $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/unit/%.d) $(BENCH_SRC:bench/%.c=$(BUILD)/bench/%.d)
