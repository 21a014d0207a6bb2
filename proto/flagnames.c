/*
 * flagnames.c - see flagnames.h.
 */
#include "flagnames.h"

#include <stdio.h>

const char *flag_names_str(uint32_t flags, const flag_name *names, size_t n, char *buf,
                           size_t len)
{
    size_t used = 0;
    if (len == 0)
        return buf;
    buf[0] = '\0';
    for (size_t i = 0; i < n; i++) {
        if (!(flags & names[i].bit))
            continue;
        int w = snprintf(buf + used, len - used, "%s%s", used ? "|" : "", names[i].name);
        if (w < 0 || (size_t)w >= len - used)
            break;
        used += (size_t)w;
    }
    if (used == 0)
        snprintf(buf, len, "none");
    return buf;
}
