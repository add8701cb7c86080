/* output.c - output files that are complete or absent, and streams (see output.h). */
#define _XOPEN_SOURCE 700   /* for SIGXFSZ */
#include "output.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

/* An interrupted run (Ctrl-C, kill) removes its temporary file too: the handler only calls
 * async-signal-safe functions, then dies of the signal as it would have. */
static char *volatile pending_tmp;

static void remove_tmp_and_die(int sig)
{
    char *tmp = pending_tmp;
    if (tmp)
        unlink(tmp);
    signal(sig, SIG_DFL);
    raise(sig);
}

static void watch_signals(void)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    for (size_t k = 0; k < sizeof sigs / sizeof sigs[0]; k++) {
        struct sigaction old, sa;
        if (sigaction(sigs[k], NULL, &old) != 0 || old.sa_handler == SIG_IGN)
            continue;  /* keep nohup's choice */
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = remove_tmp_and_die;
        sigemptyset(&sa.sa_mask);
        sigaction(sigs[k], &sa, NULL);
    }
    /* past the file size limit (ulimit -f) a write fails with EFBIG instead of killing the
     * process: the error is reported and the temporary file removed like any other */
    signal(SIGXFSZ, SIG_IGN);
}

static char *copy_of(const char *s, size_t extra)
{
    size_t n = strlen(s);
    char *c = malloc(n + 1 + extra);
    if (c)
        memcpy(c, s, n + 1);
    return c;
}

/* The file path names after following symbolic links (the last one may not exist yet), in
 * a new string; NULL with errno set (ELOOP for a cycle). */
static char *follow_links(const char *path)
{
    char *p = copy_of(path, 0);
    for (int hops = 0; p; hops++) {
        struct stat st;
        if (lstat(p, &st) != 0 || !S_ISLNK(st.st_mode))
            return p;   /* absent (created by the rename) or not a link */
        if (hops == 40) {
            free(p);
            errno = ELOOP;
            return NULL;
        }
        size_t cap = (size_t)st.st_size + 1 > 256 ? (size_t)st.st_size + 1 : 256;
        char *target = malloc(cap);
        ssize_t n = target ? readlink(p, target, cap) : -1;
        if (n < 0 || (size_t)n >= cap) {
            int e = n < 0 ? errno : ENAMETOOLONG;
            free(target);
            free(p);
            errno = target ? e : ENOMEM;
            return NULL;
        }
        target[n] = '\0';
        const char *slash = strrchr(p, '/');
        if (target[0] == '/' || !slash) {
            free(p);
            p = target;
        } else {
            /* relative to the link's folder */
            size_t dirlen = (size_t)(slash - p) + 1;
            char *joined = malloc(dirlen + (size_t)n + 1);
            if (joined) {
                memcpy(joined, p, dirlen);
                memcpy(joined + dirlen, target, (size_t)n + 1);
            }
            free(target);
            free(p);
            p = joined;
            if (!p)
                errno = ENOMEM;
        }
    }
    return NULL;
}

static int open_stream(out_file *o, const char *path)
{
    /* no O_TRUNC: a device or a pipe has nothing to truncate */
    int fd = open(path, O_WRONLY | O_NOCTTY);
    if (fd < 0 || !(o->fp = fdopen(fd, "w"))) {
        fprintf(stderr, "mbd: cannot open '%s' for writing: %s\n", path, strerror(errno));
        if (fd >= 0)
            close(fd);
        return -1;
    }
    signal(SIGXFSZ, SIG_IGN);
    return 0;
}

int out_open(out_file *o, const char *path)
{
    memset(o, 0, sizeof *o);
    if (!path || strcmp(path, "-") == 0) {
        o->fp = stdout;
        o->shown = "standard output";
        signal(SIGXFSZ, SIG_IGN);
        return 0;
    }
    o->shown = path;
    size_t len = strlen(path);
    if (len == 0 || path[len - 1] == '/') {
        fprintf(stderr, "mbd: '%s': not a file name\n", path);
        return -1;
    }
    struct stat st;
    int exists = stat(path, &st) == 0;
    if (exists && S_ISDIR(st.st_mode)) {
        fprintf(stderr, "mbd: '%s' is a folder\n", path);
        return -1;
    }
    if (exists && !S_ISREG(st.st_mode))
        return open_stream(o, path);

    o->path = follow_links(path);
    if (!o->path) {
        fprintf(stderr, "mbd: '%s': %s\n", path, strerror(errno));
        return -1;
    }
    /* ".NAME.XXXXXX" beside the target, so that rename stays within one file system */
    const char *target = o->path;
    const char *slash = strrchr(target, '/');
    size_t dirlen = slash ? (size_t)(slash - target) + 1 : 0;
    o->tmp = malloc(strlen(target) + 10);
    if (!o->tmp) {
        fprintf(stderr, "mbd: out of memory\n");
        goto fail;
    }
    memcpy(o->tmp, target, dirlen);
    sprintf(o->tmp + dirlen, ".%s.XXXXXX", target + dirlen);
    int fd = mkstemp(o->tmp);
    if (fd < 0) {
        fprintf(stderr, "mbd: cannot create a temporary file for '%s': %s\n", path,
                strerror(errno));
        goto fail;
    }
    /* mkstemp makes the file 0600: give it the existing file's permissions, or the ones a
     * plain fopen would */
    mode_t mask = umask(0);
    umask(mask);
    (void)fchmod(fd, exists ? st.st_mode & 07777 : 0666 & ~mask);
    pending_tmp = o->tmp;
    watch_signals();
    o->fp = fdopen(fd, "w");
    if (!o->fp) {
        fprintf(stderr, "mbd: '%s': %s\n", o->tmp, strerror(errno));
        close(fd);
        remove(o->tmp);
        pending_tmp = NULL;
        goto fail;
    }
    return 0;
fail:
    free(o->path);
    free(o->tmp);
    memset(o, 0, sizeof *o);
    return -1;
}

int out_failed(out_file *o)
{
    if (o->fp && ferror(o->fp) && !o->err)
        o->err = errno ? errno : EIO;
    return o->err != 0;
}

int out_commit(out_file *o)
{
    if (!o->fp)
        return -1;
    int err = o->err;
    errno = 0;
    if ((fflush(o->fp) != 0 || ferror(o->fp)) && !err)
        err = errno ? errno : EIO;
    if (!o->tmp) {
        /* a stream */
        int is_stdout = o->fp == stdout;
        if (!is_stdout && fclose(o->fp) != 0 && !err)
            err = errno ? errno : EIO;
        o->fp = NULL;
        if (err)
            fprintf(stderr, "mbd: error writing to %s%s%s: %s\n", is_stdout ? "" : "'",
                    o->shown, is_stdout ? "" : "'", strerror(err));
        return err ? -1 : 0;
    }
    /* the data must be on disk before the name points at it */
    if (!err && fsync(fileno(o->fp)) != 0 && errno != EINVAL && errno != EROFS)
        err = errno;
    if (fclose(o->fp) != 0 && !err)
        err = errno ? errno : EIO;
    o->fp = NULL;
    if (!err && rename(o->tmp, o->path) != 0)
        err = errno;
    if (err) {
        fprintf(stderr, "mbd: error writing '%s': %s\n", o->shown, strerror(err));
        remove(o->tmp);
    }
    pending_tmp = NULL;
    free(o->path);
    free(o->tmp);
    o->path = o->tmp = NULL;
    return err ? -1 : 0;
}

void out_abort(out_file *o)
{
    if (o->fp && o->tmp) {
        fclose(o->fp);
        remove(o->tmp);
        pending_tmp = NULL;
    } else if (o->fp == stdout) {
        fflush(stdout);
    } else if (o->fp) {
        fclose(o->fp);
    }
    free(o->path);
    free(o->tmp);
    memset(o, 0, sizeof *o);
}
