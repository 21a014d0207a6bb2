// The NDI Combined API's byte level (hal/ndi_bx.h) against independent
// oracles: the CRC's published check value and a second, MSB-first
// implementation written here from the polynomial; BX replies built byte by
// byte from docs/ndi.md's offsets.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

extern "C" {
#include "ndi_bx.h"
}

namespace {

uint8_t reflect8(uint8_t b)
{
    uint8_t r = 0;
    for (int i = 0; i < 8; i++)
        if (b & (1u << i))
            r |= (uint8_t)(1u << (7 - i));
    return r;
}

uint16_t reflect16(uint16_t v)
{
    uint16_t r = 0;
    for (int i = 0; i < 16; i++)
        if (v & (1u << i))
            r |= (uint16_t)(1u << (15 - i));
    return r;
}

// CRC-16 with x^16 + x^15 + x^2 + 1, computed the textbook way: MSB first
// with 0x8005 on reflected input bytes, the result reflected (RefIn/RefOut).
uint16_t crc_oracle(const std::vector<uint8_t> &d)
{
    uint16_t crc = 0;
    for (uint8_t b : d) {
        crc ^= (uint16_t)(reflect8(b) << 8);
        for (int i = 0; i < 8; i++)
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x8005) : (uint16_t)(crc << 1);
    }
    return reflect16(crc);
}

std::vector<uint8_t> bytes(const std::string &s) { return std::vector<uint8_t>(s.begin(), s.end()); }

void put16(std::vector<uint8_t> &v, uint16_t x)
{
    v.push_back((uint8_t)(x & 0xFF));
    v.push_back((uint8_t)(x >> 8));
}
void put32(std::vector<uint8_t> &v, uint32_t x)
{
    for (int i = 0; i < 4; i++)
        v.push_back((uint8_t)(x >> (8 * i)));
}
void putf(std::vector<uint8_t> &v, float f)
{
    uint32_t u;
    std::memcpy(&u, &f, 4);
    put32(v, u);
}

// A BX reply by the documented offsets: header (magic, length, header CRC),
// body, body CRC.
std::vector<uint8_t> frame(const std::vector<uint8_t> &body)
{
    std::vector<uint8_t> v;
    put16(v, 0xA5C4);
    put16(v, (uint16_t)body.size());
    put16(v, crc_oracle(v));
    v.insert(v.end(), body.begin(), body.end());
    put16(v, crc_oracle(body));
    return v;
}

// three handles: 0x0A valid, 0x0B missing (out of volume), 0x0C disabled
std::vector<uint8_t> sample_body()
{
    std::vector<uint8_t> b;
    b.push_back(3);
    b.push_back(0x0A);
    b.push_back(0x01);
    for (float f : { 0.5f, -0.5f, 0.5f, 0.5f, 12.25f, -33.5f, -1500.125f, 0.18f })
        putf(b, f);
    put32(b, 0x31);
    put32(b, 4711);
    b.push_back(0x0B);
    b.push_back(0x02);
    put32(b, 0x71);
    put32(b, 4711);
    b.push_back(0x0C);
    b.push_back(0x04);
    put16(b, 0x0004);
    return b;
}

} // namespace

TEST(NdiBx, CrcMatchesThePublishedCheckValue)
{
    const char *s = "123456789";
    EXPECT_EQ(ndi_crc16(0, s, 9), 0xBB3D); // CRC-16/ARC's check value
    EXPECT_EQ(crc_oracle(bytes(s)), 0xBB3D);
    // the NDI API guide's OKAY reply is "OKAYA896"
    EXPECT_EQ(ndi_crc16(0, "OKAY", 4), 0xA896);
}

TEST(NdiBx, CrcAgreesWithAnIndependentImplementation)
{
    std::mt19937 rng(7);
    for (int k = 0; k < 500; k++) {
        std::vector<uint8_t> d(rng() % 300);
        for (auto &x : d)
            x = (uint8_t)rng();
        EXPECT_EQ(ndi_crc16(0, d.data(), d.size()), crc_oracle(d));
        // running CRC: two pieces give the same as one
        size_t cut = d.empty() ? 0 : rng() % d.size();
        EXPECT_EQ(ndi_crc16(ndi_crc16(0, d.data(), cut), d.data() + cut, d.size() - cut),
                  crc_oracle(d));
    }
}

TEST(NdiBx, ParsesAReplyBuiltFromTheDocumentedOffsets)
{
    std::vector<uint8_t> v = frame(sample_body());
    size_t total = 0;
    ASSERT_EQ(ndi_bx_size(v.data(), 6, &total), NDI_OK);
    EXPECT_EQ(total, v.size());
    ndi_bx_reply r;
    ASSERT_EQ(ndi_bx_parse(v.data(), v.size(), &r), NDI_OK);
    ASSERT_EQ(r.n, 3);
    EXPECT_EQ(r.h[0].handle, 0x0A);
    EXPECT_EQ(r.h[0].status, NDI_HANDLE_VALID);
    EXPECT_FLOAT_EQ(r.h[0].q[0], 0.5f);
    EXPECT_FLOAT_EQ(r.h[0].q[1], -0.5f);
    EXPECT_FLOAT_EQ(r.h[0].t[0], 12.25f);
    EXPECT_FLOAT_EQ(r.h[0].t[1], -33.5f);
    EXPECT_FLOAT_EQ(r.h[0].t[2], -1500.125f);
    EXPECT_FLOAT_EQ(r.h[0].rms, 0.18f);
    EXPECT_EQ(r.h[0].port_status, 0x31u);
    EXPECT_EQ(r.h[0].frame_number, 4711u);
    EXPECT_EQ(r.h[1].status, NDI_HANDLE_MISSING);
    EXPECT_EQ(r.h[1].port_status & NDI_PORT_OUT_OF_VOLUME, NDI_PORT_OUT_OF_VOLUME);
    EXPECT_EQ(r.h[1].frame_number, 4711u);
    EXPECT_EQ(r.h[2].status, NDI_HANDLE_DISABLED);
    EXPECT_EQ(r.system_status, 0x0004);
}

TEST(NdiBx, EncodeWritesExactlyTheDocumentedBytes)
{
    ndi_bx_reply r;
    std::memset(&r, 0, sizeof(r));
    r.n = 3;
    r.h[0] = { 0x0A, 0x01, { 0.5f, -0.5f, 0.5f, 0.5f }, { 12.25f, -33.5f, -1500.125f }, 0.18f, 0x31, 4711 };
    r.h[1].handle = 0x0B;
    r.h[1].status = 0x02;
    r.h[1].port_status = 0x71;
    r.h[1].frame_number = 4711;
    r.h[2].handle = 0x0C;
    r.h[2].status = 0x04;
    r.system_status = 4;
    uint8_t out[NDI_BX_MAX_BYTES];
    size_t len = 0;
    ASSERT_EQ(ndi_bx_encode(&r, out, sizeof(out), &len), NDI_OK);
    std::vector<uint8_t> want = frame(sample_body());
    ASSERT_EQ(len, want.size());
    EXPECT_EQ(std::vector<uint8_t>(out, out + len), want);
    EXPECT_EQ(ndi_bx_encode(&r, out, len - 1, &len), NDI_E_SPACE);
}

TEST(NdiBx, CorruptedRepliesAreRefused)
{
    std::vector<uint8_t> good = frame(sample_body());
    ndi_bx_reply r;
    size_t total;
    EXPECT_EQ(ndi_bx_size(good.data(), 5, &total), NDI_E_SHORT);
    EXPECT_EQ(ndi_bx_parse(good.data(), good.size() - 1, &r), NDI_E_SHORT);

    auto bad = good;
    bad[0] ^= 1;
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_MAGIC);
    bad = good;
    bad[4] ^= 1; // header CRC
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_HDR_CRC);
    bad = good;
    bad[2] ^= 1; // length, header CRC no longer matches
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_HDR_CRC);
    // every single-bit flip in the body or its CRC is caught
    for (size_t i = 6; i < good.size(); i++)
        for (int b = 0; b < 8; b++) {
            bad = good;
            bad[i] ^= (uint8_t)(1u << b);
            EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_BODY_CRC) << i << " " << b;
        }
    // a trailing byte
    bad = good;
    bad.push_back(0);
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_MALFORMED);

    // bodies with good CRCs that do not add up
    auto body = sample_body();
    body[2] = 0x03; // unknown handle status
    bad = frame(body);
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_MALFORMED);
    body = sample_body();
    body[0] = 4; // one handle more than there are
    bad = frame(body);
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_MALFORMED);
    body = sample_body();
    body.push_back(0); // a byte after the system status
    bad = frame(body);
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_MALFORMED);
    std::vector<uint8_t> many(1, 17); // more handles than NDI_BX_MAX_HANDLES
    for (int i = 0; i < 17; i++) {
        many.push_back((uint8_t)(i + 1));
        many.push_back(0x04);
    }
    put16(many, 0);
    bad = frame(many);
    EXPECT_EQ(ndi_bx_parse(bad.data(), bad.size(), &r), NDI_E_MALFORMED);
}

TEST(NdiBx, RandomRepliesSurviveEncodeAndParse)
{
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-2000.f, 2000.f);
    for (int k = 0; k < 200; k++) {
        ndi_bx_reply r;
        std::memset(&r, 0, sizeof(r));
        r.n = (uint8_t)(rng() % (NDI_BX_MAX_HANDLES + 1));
        for (int i = 0; i < r.n; i++) {
            ndi_bx_handle &h = r.h[i];
            h.handle = (uint8_t)(i + 1);
            static const uint8_t st[3] = { 1, 2, 4 };
            h.status = st[rng() % 3];
            if (h.status == 1) {
                for (float &x : h.q)
                    x = u(rng) / 2000.f;
                for (float &x : h.t)
                    x = u(rng);
                h.rms = std::fabs(u(rng)) / 1000.f;
            }
            if (h.status != 4) {
                h.port_status = rng();
                h.frame_number = rng();
            }
        }
        r.system_status = (uint16_t)rng();
        uint8_t out[NDI_BX_MAX_BYTES];
        size_t len;
        ASSERT_EQ(ndi_bx_encode(&r, out, sizeof(out), &len), NDI_OK);
        ndi_bx_reply back;
        ASSERT_EQ(ndi_bx_parse(out, len, &back), NDI_OK);
        ASSERT_EQ(back.n, r.n);
        EXPECT_EQ(back.system_status, r.system_status);
        for (int i = 0; i < r.n; i++) {
            EXPECT_EQ(std::memcmp(&back.h[i], &r.h[i], sizeof(ndi_bx_handle)), 0) << k << " " << i;
        }
    }
}

TEST(NdiBx, AsciiCommandsAndReplies)
{
    char buf[NDI_LINE_MAX];
    size_t n = ndi_cmd_format(buf, sizeof(buf), "PINIT", "0A");
    char want[32];
    snprintf(want, sizeof(want), "PINIT:0A%04X\r", crc_oracle(bytes("PINIT:0A")));
    EXPECT_EQ(std::string(buf, n), want);
    EXPECT_EQ(ndi_cmd_format(buf, 10, "PINIT", "0A"), 0u); // does not fit

    // parse: the colon form's CRC is checked and stripped
    std::string line(want, strlen(want) - 1);
    std::vector<char> l(line.begin(), line.end());
    l.push_back('\0');
    char *name, *args;
    ASSERT_EQ(ndi_cmd_parse(l.data(), &name, &args), 0);
    EXPECT_STREQ(name, "PINIT");
    EXPECT_STREQ(args, "0A");
    std::string broken = line;
    broken[6] = 'B';
    l.assign(broken.begin(), broken.end());
    l.push_back('\0');
    EXPECT_EQ(ndi_cmd_parse(l.data(), &name, &args), NDI_ERR_BAD_CRC);
    char sp[] = "PENA 0AD";
    ASSERT_EQ(ndi_cmd_parse(sp, &name, &args), 0);
    EXPECT_STREQ(name, "PENA");
    EXPECT_STREQ(args, "0AD");
    char bare[] = "TSTART";
    ASSERT_EQ(ndi_cmd_parse(bare, &name, &args), 0);
    EXPECT_STREQ(name, "TSTART");
    EXPECT_STREQ(args, "");
    char junk[] = "bx 0001";
    EXPECT_EQ(ndi_cmd_parse(junk, &name, &args), NDI_ERR_INVALID_COMMAND);

    // replies
    n = ndi_reply_format(buf, sizeof(buf), "OKAY");
    EXPECT_EQ(std::string(buf, n), "OKAYA896\r");
    size_t plen = 0;
    EXPECT_EQ(ndi_reply_check("OKAYA896", 8, &plen), NDI_OK);
    EXPECT_EQ(plen, 4u);
    EXPECT_EQ(ndi_reply_check("OKAYA897", 8, &plen), NDI_E_BODY_CRC);
    EXPECT_EQ(ndi_reply_check("OKA", 3, &plen), NDI_E_MALFORMED);
    EXPECT_EQ(ndi_reply_error("ERROR0C", 7), 0x0C);
    EXPECT_EQ(ndi_reply_error("ERROR12", 7), 0x12);
    EXPECT_EQ(ndi_reply_error("ERRORZZ", 7), -1);
    EXPECT_EQ(ndi_reply_error("OKAY", 4), 0);
    EXPECT_STRNE(ndi_error_text(0x12), ndi_error_text(0x0C));
}
