# mk/libmodicas.mk - libmodicas as a published library (issue 12, section 1;
# docs/protocol.md "Linking a host"): the public headers staged as they are
# installed (build/include/modicas/), the pkg-config file of the build tree
# (build/lib/pkgconfig/modicas.pc) and of an installation, and the `make
# test` step `libmodicas-test`:
#   - scripts/check-public-headers.sh: every public header compiles alone
#     with only build/include/modicas on the include path (C11 and C++17),
#     and none names a firmware, hal or sim_hal header;
#   - tests/libmodicas/pc_client.c, compiled with nothing but
#     `pkg-config --cflags --libs modicas`, encodes, decodes and tries to
#     connect (domain 171, its own partition, loopback only);
#   - the soname and what the client needs (readelf);
#   - HOST_CPPFLAGS and PROTO_CPPFLAGS cannot reach a firmware or hal header.
# The shared library itself is built in mk/dds.mk (MODLIB_SO).

MODLIB_PUBLIC_HDR := host_tools/lib/libmodicas.h proto/proto.h proto/proto_wire.h proto/names.def \
                     proto/proto_text.h proto/telemetry_bits.def
MODLIB_INCDIR     := $(BUILD)/include/modicas
MODLIB_STAGED     := $(addprefix $(MODLIB_INCDIR)/,$(notdir $(MODLIB_PUBLIC_HDR)))
MODLIB_PC         := $(BUILD)/lib/pkgconfig/modicas.pc
# The installed one (`make install PREFIX=/usr` copies it to
# $(PREFIX)/lib/pkgconfig/; headers to $(PREFIX)/include/modicas/).
PREFIX            ?= /usr
MODLIB_PC_INSTALL := $(BUILD)/lib/pkgconfig/install/modicas.pc

$(MODLIB_INCDIR)/%.h: host_tools/lib/%.h
	@mkdir -p $(@D)
	cp $< $@
$(MODLIB_INCDIR)/%.h: proto/%.h
	@mkdir -p $(@D)
	cp $< $@
$(MODLIB_INCDIR)/%.def: proto/%.def
	@mkdir -p $(@D)
	cp $< $@

# prefix, libdir, includedir, rpath
modicas_pc = sed -e 's|@PREFIX@|$(1)|' -e 's|@LIBDIR@|$(2)|' -e 's|@INCLUDEDIR@|$(3)|' \
               -e 's|@RPATH@|$(4)|' -e 's|@VERSION@|$(MODLIB_VERSION)|' $< > $@

$(MODLIB_PC): host_tools/lib/modicas.pc.in mk/libmodicas.mk
	@mkdir -p $(@D)
	$(call modicas_pc,$(CURDIR)/$(BUILD),$${prefix}/lib,$${prefix}/include,-Wl$(,)-rpath$(,)$${libdir} )

$(MODLIB_PC_INSTALL): host_tools/lib/modicas.pc.in mk/libmodicas.mk
	@mkdir -p $(@D)
	$(call modicas_pc,$(PREFIX),$${prefix}/lib,$${prefix}/include,)

, := ,

.PHONY: libmodicas libmodicas-test
libmodicas: $(MODLIB_SO) $(MODLIB_STAGED) $(MODLIB_PC) $(MODLIB_PC_INSTALL)

libmodicas-test: libmodicas
	@echo "== libmodicas: public headers self-contained, a client built from pkg-config alone =="
	CC="$(CC)" CXX="$(CXX)" bash scripts/check-public-headers.sh $(MODLIB_INCDIR)
	CC="$(CC)" bash tests/libmodicas/run.sh $(BUILD)
	@echo "== the include rules: a wrong-way include is a build error =="
	@for inc in core/runtime.h control/tcl_rob.h comm/cpm.h hal.h; do \
	  if echo "#include \"$$inc\"" | $(CXX) $(HOST_CPPFLAGS) -fsyntax-only -x c++ - 2>/dev/null; then \
	    echo "host_tools (HOST_CPPFLAGS) can include $$inc"; exit 1; fi; \
	  if echo "#include \"$$inc\"" | $(CC) $(PROTO_CPPFLAGS) -fsyntax-only -x c - 2>/dev/null; then \
	    echo "proto (PROTO_CPPFLAGS) can include $$inc"; exit 1; fi; \
	done; echo "host_tools and proto cannot reach firmware/ or hal/ headers"

# (not in PROGRAMS: those are the programs of build/bin)
all: libmodicas
TEST_STEPS += libmodicas-test
TEST_BINS  += libmodicas
