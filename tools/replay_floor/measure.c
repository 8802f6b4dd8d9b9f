/* measure PROGRAM ARGS... [< in > out]: runs PROGRAM, then prints to stderr
 *   "measure: cpu_s=<user+system> peak_rss_kB=<ru_maxrss>"
 * and exits with its status. A tiny parent on purpose: a child's ru_maxrss starts from its
 * parent's resident set at fork (the kernel carries the high-water mark across exec), so measured
 * from Python or a shell it would read the interpreter's memory, not the program's. */
#include <stdio.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  const pid_t pid = fork();
  if (pid == 0) {
    execvp(argv[1], argv + 1);
    perror("measure: exec");
    _exit(127);
  }
  int status = 0;
  struct rusage usage;
  if (pid < 0 || wait4(pid, &status, 0, &usage) < 0) return 2;
  fprintf(stderr, "measure: cpu_s=%.3f peak_rss_kB=%ld\n",
          (double)(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
              1e-6 * (double)(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec),
          usage.ru_maxrss);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
