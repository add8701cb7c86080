/* output.c - output files that are complete or absent (see output.h). */
#include "output.h"

#include <errno.h>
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
}

int out_open(out_file *o, const char *path)
{
    memset(o, 0, sizeof *o);
    if (!path || strcmp(path, "-") == 0) {
        o->fp = stdout;
        return 0;
    }
    size_t len = strlen(path);
    if (len == 0 || path[len - 1] == '/') {
        fprintf(stderr, "mbd: '%s': not a file name\n", path);
        return -1;
    }
    o->path = malloc(len + 1);
    /* ".NAME.XXXXXX" beside the target, so that rename stays within one file system */
    o->tmp = malloc(len + 10);
    if (!o->path || !o->tmp) {
        fprintf(stderr, "mbd: out of memory\n");
        goto fail;
    }
    memcpy(o->path, path, len + 1);
    const char *slash = strrchr(path, '/');
    size_t dirlen = slash ? (size_t)(slash - path) + 1 : 0;
    memcpy(o->tmp, path, dirlen);
    sprintf(o->tmp + dirlen, ".%s.XXXXXX", path + dirlen);
    int fd = mkstemp(o->tmp);
    if (fd < 0) {
        fprintf(stderr, "mbd: cannot create a temporary file for '%s': %s\n", path,
                strerror(errno));
        goto fail;
    }
    /* mkstemp makes the file 0600: give it the permissions a plain fopen would */
    mode_t mask = umask(0);
    umask(mask);
    (void)fchmod(fd, 0666 & ~mask);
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

int out_commit(out_file *o)
{
    if (!o->fp)
        return -1;
    if (o->fp == stdout) {
        o->fp = NULL;
        if (fflush(stdout) != 0 || ferror(stdout)) {
            fprintf(stderr, "mbd: error writing to standard output: %s\n", strerror(errno));
            return -1;
        }
        return 0;
    }
    int err = 0;
    if (fflush(o->fp) != 0 || ferror(o->fp))
        err = errno ? errno : EIO;
    /* the data must be on disk before the name points at it */
    if (!err && fsync(fileno(o->fp)) != 0 && errno != EINVAL && errno != EROFS)
        err = errno;
    if (fclose(o->fp) != 0 && !err)
        err = errno ? errno : EIO;
    o->fp = NULL;
    if (!err && rename(o->tmp, o->path) != 0)
        err = errno;
    if (err) {
        fprintf(stderr, "mbd: error writing '%s': %s\n", o->path, strerror(err));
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
    if (o->fp && o->fp != stdout) {
        fclose(o->fp);
        remove(o->tmp);
        pending_tmp = NULL;
    } else if (o->fp == stdout) {
        fflush(stdout);
    }
    free(o->path);
    free(o->tmp);
    memset(o, 0, sizeof *o);
}
