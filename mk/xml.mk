# mk/xml.mk - modicas-console's external producer: the planning software's
# XML over TCP (host_tools/console/ext_producer.{h,c}, the schema
# proto/external.xsd embedded at build time; docs/external-interface.md),
# and its tests against a fake event consumer (tests/xml/).
#
#   make xml-test     (a `make test` step) the contract over real sockets,
#                     replies checked with xmllint against the schema, a
#                     fuzz-ish run of random bytes and truncated documents,
#                     against the producer built with ASan + UBSan, then
#                     once more (a shorter fuzz part) built with TSan
#   make xml-console-test (a `make test` step) the same contract end to end:
#                     modicas-console and modicasd --hal mujoco --clock sim
#   make gvf-cli-test (a `make test` step) `modicas gvf CLASS key=value ...`
#                     against modicasd --hal mujoco --clock sim
#
# modicas-console links $(EXT_OBJ) and $(EXT_LIBS); its objects that include
# ext_producer.h need nothing more than host_tools/console on the path.

EXT_XSD      := proto/external.xsd
EXT_GEN      := $(BUILD)/gen/xml
EXT_XSD_H    := $(EXT_GEN)/external_xsd.h
EXT_XML_CFLAGS := $(shell pkg-config --cflags libxml-2.0 2>/dev/null || echo -I/usr/include/libxml2)
EXT_LIBS     := $(shell pkg-config --libs libxml-2.0 2>/dev/null || echo -lxml2) -lpthread
EXT_CPPFLAGS := -Ihost_tools/console -I$(EXT_GEN) $(EXT_XML_CFLAGS)
EXT_OBJ      := $(OBJ)/host_tools/console/ext_producer.o
EXT_HDR      := host_tools/console/ext_producer.h host_tools/console/console_event.h

# The schema as a C array (proto_external_xsd, proto_external_xsd_len).
$(EXT_XSD_H): $(EXT_XSD) mk/xml.mk
	@mkdir -p $(@D)
	xxd -i $< | sed "s/^unsigned/static const unsigned/" > $@.tmp && mv $@.tmp $@

$(EXT_OBJ): $(EXT_XSD_H)
$(EXT_OBJ): CPPFLAGS := $(HOST_CPPFLAGS) $(EXT_CPPFLAGS)

# ---- tests ------------------------------------------------------------------------
XMLT_BIN  := $(BIN)/xml_fake_console
XMLT_ABIN := $(BIN)/xml_fake_console_asan
XMLT_SRC  := tests/xml/fake_console.c

$(XMLT_BIN): $(XMLT_SRC) $(EXT_OBJ) $(EXT_HDR) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -Iproto $(EXT_CPPFLAGS) -o $@ $(XMLT_SRC) $(EXT_OBJ) $(PROTO_LIB) $(EXT_LIBS) -lm

$(XMLT_ABIN): $(XMLT_SRC) host_tools/console/ext_producer.c $(EXT_XSD_H) $(EXT_HDR) \
              $(BUILD)/lib/libmodicas_proto_asan.a
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(SANFLAGS) $(SAN_OPT) -Iproto $(EXT_CPPFLAGS) -o $@ $(XMLT_SRC) \
	  host_tools/console/ext_producer.c $(BUILD)/lib/libmodicas_proto_asan.a $(EXT_LIBS) -lm

# ThreadSanitizer: the producer's thread against the consumer's callbacks
XMLT_TBIN := $(BIN)/xml_fake_console_tsan
XMLT_TSRC := $(XMLT_SRC) host_tools/console/ext_producer.c proto/proto.c proto/proto_names.c proto/proto_text.c
$(XMLT_TBIN): $(XMLT_TSRC) $(EXT_XSD_H) $(EXT_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(TSANFLAGS) -O1 -g1 -Iproto $(EXT_CPPFLAGS) -o $@ $(XMLT_TSRC) $(EXT_LIBS) -lm

.PHONY: xml-test gvf-cli-test
xml-test: $(XMLT_BIN) $(XMLT_ABIN) $(XMLT_TBIN)
	@echo "== external interface: XML over TCP (fake consumer, ASan, then TSan) =="
	/usr/bin/python3 tests/xml/test_external.py --fake $(XMLT_ABIN) --fake-plain $(XMLT_BIN) \
	  --xsd $(EXT_XSD) --out $(BUILD)/xml-test
	/usr/bin/python3 tests/xml/test_external.py --fake $(XMLT_TBIN) --tsan --fuzz-rounds 500 \
	  --xsd $(EXT_XSD) --out $(BUILD)/xml-test-tsan

gvf-cli-test: $(BIN)/modicas $(BIN)/modicasd $(HAL_MODULES) $(MODEL_FILES)
	@echo "== modicas gvf CLASS key=value ... =="
	bash tests/tools/test_modicas_gvf.sh $(BIN)

TEST_STEPS += xml-test gvf-cli-test
TEST_BINS  += $(XMLT_BIN) $(XMLT_ABIN) $(XMLT_TBIN)

# modicas-console (mk/host_console.mk, read before this fragment) links the
# producer: its object and libxml2 added to that one program's link.
ifdef CONSOLE_BIN
$(CONSOLE_BIN): $(EXT_OBJ)
$(CONSOLE_BIN): CONSOLE_OBJ += $(EXT_OBJ)
$(CONSOLE_BIN): HOST_LINK += $(EXT_LIBS)

# The same contract end to end: modicas-console's own consumer, libmodicas,
# modicasd --hal mujoco --clock sim --pace 1 (DDS domain 152, loopback).
.PHONY: xml-console-test
xml-console-test: $(CONSOLE_BIN) $(BIN)/modicas $(BIN)/modicasd $(HAL_MODULES) $(MODEL_FILES)
	@echo "== external interface end to end: modicas-console + modicasd (mujoco) =="
	/usr/bin/python3 tests/xml/test_console_xml.py --build $(BUILD) --xsd $(EXT_XSD) --out $(BUILD)/xml-console-test

TEST_STEPS += xml-console-test
endif

# ---- the libFuzzer harness `xml` (DEVELOPERS.md "Fuzzing"; run by fuzz-test
# with the others: mk/fuzz.mk is read before this fragment) --------------------
FUZZ_XML     := $(BIN)/fuzz_xml
FUZZ_SRC_xml := host_tools/console/ext_producer.c proto/proto.c proto/proto_names.c proto/proto_text.c
$(FUZZ_XML): tests/fuzz/fuzz_xml.c $(FUZZ_SRC_xml) $(EXT_XSD_H) $(EXT_HDR) $(FUZZ_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(EXT_CPPFLAGS) -o $@ tests/fuzz/fuzz_xml.c $(FUZZ_SRC_xml) $(EXT_LIBS) -lm
FUZZ_NAMES += xml
FUZZ_BINS  += $(FUZZ_XML)
fuzz-build fuzz-test fuzz: $(FUZZ_XML)
TEST_BINS  += $(FUZZ_XML)
