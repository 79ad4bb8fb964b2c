/* Reading proxy.conf.  inih splits the "key = value" lines; as in
 * config_ini.c, it reads through our own line reader, which counts lines,
 * refuses over-long lines and control bytes, and handles every section header
 * itself (inih hands the handler neither line numbers nor empty sections).
 * The value checks (endpoints, integers) and the problem list are the ones of
 * vibd's configuration (config_internal.h). */
#include "proxy_config.h"

#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "config_internal.h"

#define NO_SECTION (-1)   /* before the first header */
#define SKIPPED (-2)      /* under a header that was refused */
#define PROXY_SECTION (-3)
#define KEYS_MAX 8        /* keys a section can hold (known ones, once each) */

typedef struct {
    const char *file;
    const char *p;                /* rest of the text */
    size_t left;
    int line;
    int cur;                      /* instance index, PROXY_SECTION, NO_SECTION or SKIPPED */
    bool proxy_seen;
    int proxy_line;
    /* Keys already given in the current section (duplicates), with lines. */
    char seen[KEYS_MAX][VIBD_KEY_MAX + 1];
    int seen_line[KEYS_MAX];
    size_t nseen;
    bool inst_publish, inst_query;
    vibd_proxy_config *cfg;
    vibd_config_problems *probs;
} reader;

void vibd_proxy_config_defaults(vibd_proxy_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    snprintf(cfg->publish, sizeof cfg->publish, "tcp://127.0.0.1:5566");
    snprintf(cfg->query, sizeof cfg->query, "tcp://127.0.0.1:5565");
    cfg->timeout_ms = 1000;
    cfg->inflight = 16;
    cfg->refresh_s = 10;
    cfg->log_level = VIBD_LOG_INFO;
}

int vibd_proxy_config_instance(const vibd_proxy_config *cfg, const char *name)
{
    for (size_t i = 0; i < cfg->ninstances; i++)
        if (!strcmp(cfg->instances[i].name, name))
            return (int)i;
    return -1;
}

static bool blank(char c) { return c == ' ' || c == '\t'; }

static const char *label(const reader *r, char *buf, size_t cap)
{
    if (r->cur == PROXY_SECTION)
        snprintf(buf, cap, "proxy");
    else
        snprintf(buf, cap, "instance %s", r->cfg->instances[r->cur].name);
    return buf;
}

/* The end of the section before the next header (or the end of the file):
 * an instance must have both endpoints. */
static void end_section(reader *r)
{
    if (r->cur >= 0) {
        vibd_proxy_instance *in = &r->cfg->instances[r->cur];
        char lb[VIBD_LABEL_SIZE];
        label(r, lb, sizeof lb);
        if (!r->inst_publish)
            vibd_problem_add(r->probs, r->file, in->line, lb,
                             "publish: missing (the endpoint the instance's vibd publishes on)");
        if (!r->inst_query)
            vibd_problem_add(r->probs, r->file, in->line, lb,
                             "query: missing (the endpoint the instance's vibd answers on)");
    }
    r->nseen = 0;
    r->inst_publish = r->inst_query = false;
}

static void section_line(reader *r, const char *s, size_t len)
{
    end_section(r);
    r->cur = SKIPPED;
    const char *close = memchr(s, ']', len);
    if (!close) {
        vibd_problem_add(r->probs, r->file, r->line, NULL, "section header without ']'");
        return;
    }
    for (const char *t = close + 1; t < s + len; t++) {
        if (*t == ';' || *t == '#')
            break;
        if (!blank(*t)) {
            vibd_problem_add(r->probs, r->file, r->line, NULL, "text after the section header");
            return;
        }
    }
    char inner[VIBD_TEXT_SIZE];
    size_t n = (size_t)(close - s - 1);
    memcpy(inner, s + 1, n);
    inner[n] = '\0';
    char *words[3] = {NULL, NULL, NULL};
    size_t nw = 0;
    for (char *t = inner; *t && nw < 3;) {
        while (blank(*t))
            *t++ = '\0';
        if (!*t)
            break;
        words[nw++] = t;
        while (*t && !blank(*t))
            t++;
    }
    if (nw == 0) {
        vibd_problem_add(r->probs, r->file, r->line, NULL, "empty section name []");
        return;
    }
    if (!strcmp(words[0], "proxy")) {
        if (nw > 1) {
            vibd_problem_add(r->probs, r->file, r->line, "proxy", "[proxy] takes no name");
            return;
        }
        if (r->proxy_seen) {
            vibd_problem_add(r->probs, r->file, r->line, "proxy",
                             "duplicate section (first at line %d)", r->proxy_line);
            return;
        }
        r->proxy_seen = true;
        r->proxy_line = r->line;
        r->cur = PROXY_SECTION;
        return;
    }
    if (strcmp(words[0], "instance")) {
        char w[40];
        snprintf(w, sizeof w, "%.32s%s", words[0], strlen(words[0]) > 32 ? "..." : "");
        vibd_problem_add(r->probs, r->file, r->line, w,
                         "unknown section (sections: [proxy], [instance NAME])");
        return;
    }
    if (nw != 2) {
        vibd_problem_add(r->probs, r->file, r->line, "instance",
                         nw < 2 ? "needs a name: [instance NAME]"
                                : "a name is one word: [instance NAME]");
        return;
    }
    char lb[VIBD_LABEL_SIZE];
    snprintf(lb, sizeof lb, "instance %.36s", words[1]);
    if (!vibd_config_name_valid(words[1])) {
        vibd_problem_add(r->probs, r->file, r->line, lb,
                         "bad name '%.40s': 1 to %d characters of A-Z a-z 0-9 _ . -", words[1],
                         VIBD_NAME_MAX);
        return;
    }
    int dup = vibd_proxy_config_instance(r->cfg, words[1]);
    if (dup >= 0) {
        vibd_problem_add(r->probs, r->file, r->line, lb, "duplicate section (first at line %d)",
                         r->cfg->instances[dup].line);
        return;
    }
    if (r->cfg->ninstances >= VIBD_PROXY_INSTANCES_MAX) {
        vibd_problem_add(r->probs, r->file, r->line, lb, "more than %d [instance] sections",
                         VIBD_PROXY_INSTANCES_MAX);
        return;
    }
    vibd_proxy_instance *in = &r->cfg->instances[r->cfg->ninstances];
    memset(in, 0, sizeof *in);
    snprintf(in->name, sizeof in->name, "%s", words[1]);
    in->line = r->line;
    r->cur = (int)r->cfg->ninstances++;
}

/* inih's fgets: one line at a time, or an empty comment for a line handled
 * (or refused) here. */
static char *read_line(char *buf, int num, void *stream)
{
    reader *r = stream;
    if (r->left == 0 || num < 4)
        return NULL;
    const char *s = r->p;
    const char *nl = memchr(s, '\n', r->left);
    size_t len = nl ? (size_t)(nl - s) : r->left;
    r->p += nl ? len + 1 : len;
    r->left -= nl ? len + 1 : len;
    r->line++;
    static const char comment[] = ";\n";
    memcpy(buf, comment, sizeof comment);
    if (len > 0 && s[len - 1] == '\r')
        len--;
    if (r->line == 1 && len >= 3 && !memcmp(s, "\xEF\xBB\xBF", 3))
        s += 3, len -= 3;
    size_t max = (size_t)num - 2 < VIBD_CONFIG_MAX_LINE ? (size_t)num - 2 : VIBD_CONFIG_MAX_LINE;
    if (len > max) {
        vibd_problem_add(r->probs, r->file, r->line, NULL, "line longer than %zu bytes", max);
        return buf;
    }
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)s[i];
        if ((c < 0x20 && c != '\t') || c == 0x7F) {
            vibd_problem_add(r->probs, r->file, r->line, NULL,
                             "control character 0x%02X at column %zu", c, i + 1);
            return buf;
        }
    }
    while (len > 0 && blank(*s))
        s++, len--;
    while (len > 0 && blank(s[len - 1]))
        len--;
    if (len == 0 || *s == ';' || *s == '#')
        return buf;
    if (*s == '[') {
        section_line(r, s, len);
        return buf;
    }
    if (!memchr(s, '=', len) && !memchr(s, ':', len)) {
        vibd_problem_add(r->probs, r->file, r->line, NULL,
                         "expected 'key = value' or a [section] header");
        return buf;
    }
    memcpy(buf, s, len);
    buf[len] = '\n';
    buf[len + 1] = '\0';
    return buf;
}

static void endpoint(reader *r, const char *lb, const char *key, const char *value,
                     bool connect, char *out)
{
    char why[128];
    if (vibd_value_endpoint(value, why, sizeof why)) {
        vibd_problem_add(r->probs, r->file, r->line, lb, "%s = %s: %s", key, value, why);
        return;
    }
    if (connect && (strchr(value, '*') || !strncmp(value, "inproc://", 9))) {
        vibd_problem_add(r->probs, r->file, r->line, lb,
                         "%s = %s: the proxy connects here: give the host and port vibd binds "
                         "(no '*', no inproc://)", key, value);
        return;
    }
    snprintf(out, VIBD_TEXT_SIZE, "%s", value);
}

static void uint_key(reader *r, const char *lb, const char *key, const char *value,
                     unsigned max, unsigned *out)
{
    unsigned long long v;
    char why[128];
    if (vibd_value_uint(value, 1, max, &v, why, sizeof why)) {
        vibd_problem_add(r->probs, r->file, r->line, lb, "%s = %s: %s", key, value, why);
        return;
    }
    *out = (unsigned)v;
}

static int on_entry(void *user, const char *section, const char *key, const char *value)
{
    (void)section;   /* inih never sees a header: the reader keeps the section */
    reader *r = user;
    if (r->cur == SKIPPED)
        return 1;
    if (r->cur == NO_SECTION) {
        vibd_problem_add(r->probs, r->file, r->line, NULL,
                         "%.40s: key before the first [section] header", key);
        return 1;
    }
    char lb[VIBD_LABEL_SIZE];
    label(r, lb, sizeof lb);
    if (!*key) {
        vibd_problem_add(r->probs, r->file, r->line, lb, "= %s: no key before '='", value);
        return 1;
    }
    for (size_t i = 0; i < r->nseen; i++)
        if (!strcmp(r->seen[i], key)) {
            vibd_problem_add(r->probs, r->file, r->line, lb,
                             "%.40s: duplicate key (first at line %d)", key, r->seen_line[i]);
            return 1;
        }
    bool known = true;
    if (r->cur == PROXY_SECTION) {
        vibd_proxy_config *c = r->cfg;
        if (!strcmp(key, "publish")) {
            endpoint(r, lb, key, value, false, c->publish);
        } else if (!strcmp(key, "query")) {
            endpoint(r, lb, key, value, false, c->query);
        } else if (!strcmp(key, "timeout_ms")) {
            uint_key(r, lb, key, value, VIBD_PROXY_TIMEOUT_MS_MAX, &c->timeout_ms);
        } else if (!strcmp(key, "inflight")) {
            uint_key(r, lb, key, value, VIBD_PROXY_INFLIGHT_MAX, &c->inflight);
        } else if (!strcmp(key, "refresh_s")) {
            uint_key(r, lb, key, value, VIBD_PROXY_REFRESH_S_MAX, &c->refresh_s);
        } else if (!strcmp(key, "log_level")) {
            bool ok = false;
            for (int l = VIBD_LOG_ERROR; l <= VIBD_LOG_DEBUG && !ok; l++)
                if (!strcmp(value, vibd_log_level_name((vibd_log_level)l))) {
                    c->log_level = (vibd_log_level)l;
                    ok = true;
                }
            if (!ok)
                vibd_problem_add(r->probs, r->file, r->line, lb,
                                 "log_level = %s: not a log level (error, warning, info, debug)",
                                 value);
        } else {
            known = false;
            vibd_problem_add(r->probs, r->file, r->line, lb,
                             "%.40s: unknown key (keys of [proxy]: publish, query, timeout_ms, "
                             "inflight, refresh_s, log_level)", key);
        }
    } else {
        vibd_proxy_instance *in = &r->cfg->instances[r->cur];
        if (!strcmp(key, "publish")) {
            r->inst_publish = true;
            endpoint(r, lb, key, value, true, in->publish);
        } else if (!strcmp(key, "query")) {
            r->inst_query = true;
            endpoint(r, lb, key, value, true, in->query);
        } else {
            known = false;
            vibd_problem_add(r->probs, r->file, r->line, lb,
                             "%.40s: unknown key (keys of [instance NAME]: publish, query)", key);
        }
    }
    if (known && r->nseen < KEYS_MAX) {
        snprintf(r->seen[r->nseen], sizeof r->seen[0], "%s", key);
        r->seen_line[r->nseen++] = r->line;
    }
    return 1;
}

/* Two instances on one endpoint, or the proxy binding an endpoint it also
 * connects to, is a mistake worth naming. */
static void cross_checks(const char *name, vibd_proxy_config *cfg, vibd_config_problems *probs)
{
    if (!strcmp(cfg->publish, cfg->query))
        vibd_problem_add(probs, name, 0, NULL, "[proxy] publish and query are both %s",
                         cfg->query);
    for (size_t i = 0; i < cfg->ninstances; i++) {
        const vibd_proxy_instance *a = &cfg->instances[i];
        if (!a->publish[0] || !a->query[0])
            continue;
        if (!strcmp(a->publish, a->query))
            vibd_problem_add(probs, name, a->line, NULL,
                             "[instance %s] publish and query are both %s", a->name, a->query);
        const char *own[] = {cfg->publish, cfg->query};
        for (int k = 0; k < 2; k++)
            if (!strcmp(a->publish, own[k]) || !strcmp(a->query, own[k]))
                vibd_problem_add(probs, name, a->line, NULL,
                                 "[instance %s] %s is the proxy's own [proxy] %s", a->name,
                                 own[k], k ? "query" : "publish");
        for (size_t j = 0; j < i; j++) {
            const vibd_proxy_instance *b = &cfg->instances[j];
            if (!strcmp(a->query, b->query) || !strcmp(a->publish, b->publish))
                vibd_problem_add(probs, name, a->line, NULL,
                                 "[instance %s] has an endpoint of [instance %s] (line %d)",
                                 a->name, b->name, b->line);
        }
    }
}

int vibd_proxy_config_parse(const char *name, const char *text, size_t len,
                            vibd_proxy_config *cfg, vibd_config_problems *probs)
{
    memset(probs, 0, sizeof *probs);
    vibd_proxy_config_defaults(cfg);
    reader r = {.file = name, .p = text, .left = len, .cur = NO_SECTION, .cfg = cfg,
                .probs = probs};
    int rc = ini_parse_stream(read_line, &r, on_entry, &r);
    end_section(&r);
    if (rc == -2)
        vibd_problem_add(probs, name, 0, NULL, "out of memory while reading");
    else if (rc > 0 && probs->count == 0)
        vibd_problem_add(probs, name, rc, NULL, "syntax error");
    if (cfg->ninstances == 0)
        vibd_problem_add(probs, name, 0, NULL,
                         "no [instance NAME] section: the proxy needs at least one vibd");
    cross_checks(name, cfg, probs);
    vibd_problems_sort(probs);
    return probs->count || probs->more ? VIB_EINVAL : VIB_OK;
}

int vibd_proxy_config_load(const char *path, vibd_proxy_config *cfg,
                           vibd_config_problems *probs)
{
    memset(probs, 0, sizeof *probs);
    vibd_proxy_config_defaults(cfg);
    /* O_NONBLOCK: opening a FIFO must not hang; only regular files are read. */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        vibd_problem_add(probs, path, 0, NULL, "cannot open: %s", strerror(errno));
        return VIB_EINVAL;
    }
    struct stat st;
    if (fstat(fd, &st) || !S_ISREG(st.st_mode)) {
        vibd_problem_add(probs, path, 0, NULL, "not a regular file");
        close(fd);
        return VIB_EINVAL;
    }
    static char text[VIBD_PROXY_CONFIG_MAX_BYTES + 1];
    size_t len = 0;
    for (;;) {
        ssize_t got = read(fd, text + len, sizeof text - len);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            vibd_problem_add(probs, path, 0, NULL, "cannot read: %s", strerror(errno));
            close(fd);
            return VIB_EINVAL;
        }
        if (got == 0)
            break;
        len += (size_t)got;
        if (len > VIBD_PROXY_CONFIG_MAX_BYTES) {
            vibd_problem_add(probs, path, 0, NULL, "larger than %d bytes",
                             VIBD_PROXY_CONFIG_MAX_BYTES);
            close(fd);
            return VIB_EINVAL;
        }
    }
    close(fd);
    return vibd_proxy_config_parse(path, text, len, cfg, probs);
}
