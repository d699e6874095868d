/* The candump log format (candump.h). */
#include "candump.h"

#include <stdio.h>
#include <string.h>

static int hexval(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

const char *lslam_candump_str(lslam_candump_result_t r)
{
    switch (r) {
    case LSLAM_CANDUMP_OK: return "ok";
    case LSLAM_CANDUMP_EMPTY: return "empty line";
    case LSLAM_CANDUMP_BAD_TIME: return "expected '(seconds.microseconds)' first";
    case LSLAM_CANDUMP_BAD_IFACE: return "expected an interface name (at most 15 characters)";
    case LSLAM_CANDUMP_BAD_ID: return "expected a frame id of 3 (standard) or 8 (extended) hex digits";
    case LSLAM_CANDUMP_BAD_DATA: return "expected the data as at most 8 bytes of hex pairs (or R for a remote frame)";
    case LSLAM_CANDUMP_FD: return "a CAN FD frame (not read)";
    default: return "unknown";
    }
}

lslam_candump_result_t lslam_candump_parse(const char *line, size_t n, int64_t *t_us, char iface[16],
                                           lslam_can_frame_t *f)
{
    size_t i = 0;
    while (i < n && is_space(line[i])) i++;
    if (i == n) return LSLAM_CANDUMP_EMPTY;
    /* (seconds.micros) */
    if (line[i] != '(') return LSLAM_CANDUMP_BAD_TIME;
    i++;
    uint64_t sec = 0;
    size_t nd = 0;
    while (i < n && line[i] >= '0' && line[i] <= '9') {
        if (++nd > 12) return LSLAM_CANDUMP_BAD_TIME; /* beyond any epoch time */
        sec = sec * 10u + (uint64_t)(line[i] - '0');
        i++;
    }
    if (nd == 0 || i >= n || line[i] != '.') return LSLAM_CANDUMP_BAD_TIME;
    i++;
    uint64_t us = 0;
    nd = 0;
    while (i < n && line[i] >= '0' && line[i] <= '9') {
        if (++nd > 6) return LSLAM_CANDUMP_BAD_TIME;
        us = us * 10u + (uint64_t)(line[i] - '0');
        i++;
    }
    if (nd == 0 || i >= n || line[i] != ')') return LSLAM_CANDUMP_BAD_TIME;
    i++;
    /* interface */
    size_t sp = 0;
    while (i < n && is_space(line[i])) {
        i++;
        sp++;
    }
    if (sp == 0) return LSLAM_CANDUMP_BAD_IFACE;
    size_t k = 0;
    while (i < n && !is_space(line[i])) {
        const unsigned char c = (unsigned char)line[i];
        if (k >= 15 || c < 0x21u || c > 0x7Eu) return LSLAM_CANDUMP_BAD_IFACE; /* printable ASCII only */
        iface[k++] = line[i++];
    }
    if (k == 0) return LSLAM_CANDUMP_BAD_IFACE;
    iface[k] = '\0';
    sp = 0;
    while (i < n && is_space(line[i])) {
        i++;
        sp++;
    }
    if (sp == 0 || i == n) return LSLAM_CANDUMP_BAD_ID;
    /* ID# */
    uint32_t id = 0;
    nd = 0;
    while (i < n && line[i] != '#') {
        const int h = hexval(line[i]);
        if (h < 0 || ++nd > 8) return LSLAM_CANDUMP_BAD_ID;
        id = (id << 4) | (uint32_t)h;
        i++;
    }
    if (i == n || (nd != 3 && nd != 8)) return LSLAM_CANDUMP_BAD_ID;
    i++; /* '#' */
    lslam_can_frame_t fr;
    memset(&fr, 0, sizeof(fr));
    if (nd == 3) {
        if (id > LSLAM_CAN_SFF_MASK) return LSLAM_CANDUMP_BAD_ID;
        fr.id = id;
    } else {
        if (id & 0xC0000000u) return LSLAM_CANDUMP_BAD_ID; /* only the error flag may stand above 29 bits */
        fr.id = (id & LSLAM_CAN_ERR_FLAG) ? id : (id | LSLAM_CAN_EFF_FLAG);
    }
    if (i < n && line[i] == '#') return LSLAM_CANDUMP_FD;
    if (i < n && (line[i] == 'R' || line[i] == 'r')) {
        fr.id |= LSLAM_CAN_RTR_FLAG;
        i++;
        if (i < n && line[i] >= '0' && line[i] <= '8') {
            fr.len = (uint8_t)(line[i] - '0');
            i++;
        }
        if (i < n && !is_space(line[i])) return LSLAM_CANDUMP_BAD_DATA;
    } else {
        while (i < n && !is_space(line[i])) {
            if (line[i] == '.') {
                i++;
                continue;
            }
            const int h1 = hexval(line[i]);
            const int h2 = i + 1 < n ? hexval(line[i + 1]) : -1;
            if (h1 < 0 || h2 < 0 || fr.len >= 8u) return LSLAM_CANDUMP_BAD_DATA;
            fr.data[fr.len++] = (uint8_t)(h1 * 16 + h2);
            i += 2;
        }
    }
    *t_us = (int64_t)(sec * 1000000u + us);
    *f = fr;
    return LSLAM_CANDUMP_OK;
}

int lslam_candump_format(char *buf, size_t n, int64_t t_us, const char *iface, const lslam_can_frame_t *f)
{
    if (t_us < 0 || f->len > 8u || strlen(iface) > 15 || (f->id & LSLAM_CAN_RTR_FLAG)) {
        return -1;
    }
    char id[16];
    if (f->id & (LSLAM_CAN_EFF_FLAG | LSLAM_CAN_ERR_FLAG)) {
        snprintf(id, sizeof(id), "%08X", (unsigned)(f->id & (LSLAM_CAN_EFF_MASK | LSLAM_CAN_ERR_FLAG)));
    } else {
        snprintf(id, sizeof(id), "%03X", (unsigned)(f->id & LSLAM_CAN_SFF_MASK));
    }
    char data[17];
    for (unsigned b = 0; b < f->len; b++) {
        snprintf(&data[(size_t)2 * b], 3, "%02X", f->data[b]);
    }
    data[(size_t)2 * f->len] = '\0';
    const int w = snprintf(buf, n, "(%010lld.%06lld) %s %s#%s\n", (long long)(t_us / 1000000), (long long)(t_us % 1000000),
                           iface, id, data);
    return (w < 0 || (size_t)w >= n) ? -1 : w;
}
