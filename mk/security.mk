# mk/security.mk - DDS Security (issue 9, section 3; docs/security.md):
# the test PKI, the security tests and what links the security module.
#
#   make pki              a test PKI into build/pki/ (scripts/make-pki.sh)
#   make security-test    the security tests (tests/security/run.sh)
#
# proto/dds_security.c comes in with libmodicas_proto (PROTO_SRC, both ends use
# it); it needs OpenSSL's libcrypto (the security plugins use the same library).

FW_LIBS  += -lcrypto
DDS_LIBS += -lcrypto

PKI_DIR := $(BUILD)/pki
PKI_STAMP := $(PKI_DIR)/.done

$(PKI_STAMP): scripts/make-pki.sh
	scripts/make-pki.sh $(PKI_DIR)
	@touch $@

.PHONY: pki security-test
pki: $(PKI_STAMP)

SEC_PEER := $(BIN)/sec_peer
$(OBJ)/tests/security/sec_peer.o: $(DDS_GEN_H)
$(OBJ)/tests/security/sec_peer.o: CPPFLAGS += -I$(DDS_GEN)

$(SEC_PEER): $(OBJ)/tests/security/sec_peer.o $(FW_LIB) $(KIN_LIB) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -o $@ $< -Wl,--start-group $(FW_LIB) $(KIN_LIB) $(PROTO_LIB) -Wl,--end-group $(DDS_LIBS) -lpthread -lm

security-test: $(PKI_STAMP) $(BIN)/modicasd $(BIN)/modicas $(SEC_PEER) $(BIN)/modicas-console
	@echo "== DDS Security: authentication, access control, the host-id binding =="
	bash tests/security/run.sh $(BIN) $(PKI_DIR) $(BUILD)/security-test

# make bench: comm.json gets the "security" block (bench/bench_comm.cpp).
bench-comm: $(PKI_STAMP)
BENCH_COMM_ARGS += --pki $(PKI_DIR)

PROGRAMS   += $(SEC_PEER)
all: $(SEC_PEER)
TEST_STEPS += security-test
TEST_BINS  += $(SEC_PEER) $(PKI_STAMP)
