/* The floor for `strapdown run`: what any 100 Hz compass node on this machine pays at least. It
 * sleeps to each frame's absolute start (clock_nanosleep), takes a sample (a clock read), solves
 * the README's equations on it (pitch, roll, tilt-compensated heading, |field|, dip), and writes
 * as many candump lines per second as the node sends, one line-buffered write() each, to the same
 * kind of file. No set/reset, no validity logic, no executive. At exit it prints the same
 * resources and latency lines as `strapdown run` (getrusage; sample -> return of the write()).
 * Used by tools/measure-node.sh.
 *   node_floor SECONDS RATE_HZ FRAMES_PER_S LOGFILE */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

static long long now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void sleep_until(long long t_ns) {
  struct timespec ts = {t_ns / 1000000000LL, t_ns % 1000000000LL};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
}

enum { kBins = 1000, kBinNs = 10000 }; /* the node's latency probe: a 10 us histogram */
static unsigned long long histogram[kBins + 1];

static double percentile(unsigned long long count, double p) {
  const unsigned long long rank = (unsigned long long)ceil(p * (double)count);
  unsigned long long seen = 0;
  for (int i = 0; i <= kBins; ++i) {
    seen += histogram[i];
    if (seen >= rank && rank > 0) return (i + 0.5) * kBinNs * 1e-3;
  }
  return 0.0;
}

int main(int argc, char** argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: node_floor SECONDS RATE_HZ FRAMES_PER_S LOGFILE\n");
    return 2;
  }
  const double seconds = atof(argv[1]), rate_Hz = atof(argv[2]), frames_per_s = atof(argv[3]);
  FILE* log = fopen(argv[4], "w");
  if (log == NULL) return 2;
  setvbuf(log, NULL, _IOLBF, 1 << 16);
  const double deg = 180.0 / M_PI;
  const long long period_ns = (long long)llround(1e9 / rate_Hz);
  const long long frames = (long long)llround(seconds * rate_Hz);
  const double can_per_frame = frames_per_s / rate_Hz;
  double can_due = 0.0, checksum = 0.0;
  unsigned long long writes = 0, samples = 0;
  const long long start_ns = now_ns();
  long long next_ns = start_ns;
  for (long long i = 0; i < frames; ++i) {
    sleep_until(next_ns);
    next_ns += period_ns;
    const long long sample_ns = now_ns();
    /* A sample: the body turning at 3 deg/s, 5 deg of pitch, -3 of roll, in a 0.5 G field at 60 dip. */
    const double h = 3.0 / deg * (double)i / rate_Hz, th = 5.0 / deg, ph = -3.0 / deg;
    const double hn = 0.25, dn = 0.433;
    const double bx = hn * cos(h) * cos(th) - dn * sin(th);
    const double by0 = -hn * sin(h), bz0 = hn * cos(h) * sin(th) + dn * cos(th);
    const double mx = bx, my = by0 * cos(ph) + bz0 * sin(ph), mz = -by0 * sin(ph) + bz0 * cos(ph);
    const double fx = sin(th), fy = -cos(th) * sin(ph), fz = -cos(th) * cos(ph);
    const double pitch = atan2(fx, sqrt(fy * fy + fz * fz));
    const double roll = atan2(-fy, -fz);
    const double xh = mx * cos(pitch) + (my * sin(roll) + mz * cos(roll)) * sin(pitch);
    const double yh = my * cos(roll) - mz * sin(roll);
    const double down = -mx * sin(pitch) + (my * sin(roll) + mz * cos(roll)) * cos(pitch);
    double heading = atan2(-yh, xh) * deg;
    if (heading < 0) heading += 360.0;
    const double field = sqrt(mx * mx + my * my + mz * mz);
    const double dip = atan2(down, sqrt(xh * xh + yh * yh)) * deg;
    checksum += heading + field + dip;
    /* The node's frames: CANaerospace data frames, one candump line and one write() each. */
    can_due += can_per_frame;
    int sent = 0;
    for (; can_due >= 1.0; can_due -= 1.0, ++sent) {
      struct timespec rt;
      clock_gettime(CLOCK_REALTIME, &rt);
      const unsigned value = (unsigned)(heading * 100.0);
      fprintf(log, "(%lld.%06ld) can0 12C#%02X0A%02X00%08X\n", (long long)rt.tv_sec, rt.tv_nsec / 1000,
              (unsigned)(i & 0xFF), (unsigned)(writes & 0xFF), value);
      ++writes;
    }
    if (sent > 0) {
      const long long latency_ns = now_ns() - sample_ns;
      ++histogram[latency_ns / kBinNs < kBins ? latency_ns / kBinNs : kBins];
      ++samples;
    }
  }
  const double wall_s = (double)(now_ns() - start_ns) * 1e-9;
  fclose(log);
  struct rusage u;
  getrusage(RUSAGE_SELF, &u);
  const double cpu_s = (double)(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * (double)(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  long rss_pages = 0;
  FILE* statm = fopen("/proc/self/statm", "r");
  if (statm != NULL) {
    if (fscanf(statm, "%*d %ld", &rss_pages) != 1) rss_pages = 0;
    fclose(statm);
  }
  printf("floor: %lld frames, %llu CAN lines written (checksum %.3f)\n", frames, writes, checksum);
  printf("  latency sample -> CAN write(): median %.0f us, 99th percentile %.0f us (%llu publishes)\n",
         percentile(samples, 0.5), percentile(samples, 0.99), samples);
  printf("  resources: CPU %.3f s in %.1f s wall (%.2f %% of one core), resident %ld kB now, %ld kB peak\n", cpu_s,
         wall_s, wall_s > 0 ? 100.0 * cpu_s / wall_s : 0.0, rss_pages * (sysconf(_SC_PAGESIZE) / 1024), u.ru_maxrss);
  return 0;
}
