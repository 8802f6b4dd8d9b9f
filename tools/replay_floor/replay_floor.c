/* The floor for `strapdown replay`: a minimal C program doing the same read-compute-write on a
 * sensors.csv -- fgets, strtod, the README's equations (pitch, roll, tilt-compensated heading,
 * |field|, dip), printf of the same 13 solution columns in the same format. No validity logic, no
 * calibration, no monitors: what any program that replays such a file has to pay at least.
 * Used by tools/replay-vs-c.sh, which prints how strapdown replay compares.
 *   replay_floor < sensors.csv > solution.csv */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { kTime, kMx, kMy, kMz, kAx, kAy, kAz, kCount };
static const char* const kNames[kCount] = {"time_s", "mag_x_G", "mag_y_G", "mag_z_G", "acc_x_g", "acc_y_g", "acc_z_g"};

int main(void) {
  static char line[65536];
  int index[kCount];
  double cell[64];
  const double deg = 180.0 / M_PI;
  if (!fgets(line, sizeof line, stdin)) return 2;
  int n = 0;
  for (int k = 0; k < kCount; ++k) index[k] = -1;
  for (char* name = strtok(line, ",\r\n"); name != NULL && n < 64; name = strtok(NULL, ",\r\n"), ++n) {
    for (int k = 0; k < kCount; ++k) {
      if (strcmp(name, kNames[k]) == 0) index[k] = n;
    }
  }
  for (int k = 0; k < kCount; ++k) {
    if (index[k] < 0) {
      fprintf(stderr, "replay_floor: missing column %s\n", kNames[k]);
      return 2;
    }
  }
  puts("time_s,heading_mag_deg,pitch_deg,roll_deg,heading_rate_deg_s,heading_valid,attitude_valid,flags,field_mG,"
       "dip_deg,heading_true_deg,declination_deg,heading_true_valid");
  while (fgets(line, sizeof line, stdin)) {
    char* p = line;
    int c = 0;
    for (; c < 64; ++c) {
      char* end;
      cell[c] = strtod(p, &end);
      if (*end != ',') break;
      p = end + 1;
    }
    const double mx = cell[index[kMx]], my = cell[index[kMy]], mz = cell[index[kMz]];
    const double fx = cell[index[kAx]], fy = cell[index[kAy]], fz = cell[index[kAz]];
    const double pitch = atan2(fx, sqrt(fy * fy + fz * fz));
    const double roll = atan2(-fy, -fz);
    const double xh = mx * cos(pitch) + (my * sin(roll) + mz * cos(roll)) * sin(pitch);
    const double yh = my * cos(roll) - mz * sin(roll);
    const double down = -mx * sin(pitch) + (my * sin(roll) + mz * cos(roll)) * cos(pitch);
    double heading = atan2(-yh, xh) * deg;
    if (heading < 0) heading += 360.0;
    const double field = sqrt(mx * mx + my * my + mz * mz);
    const double dip = atan2(down, sqrt(xh * xh + yh * yh)) * deg;
    printf("%.9f,%.9f,%.9f,%.9f,%.6f,%d,%d,%u,%.4f,%.6f,%.9f,%.6f,%d\n", cell[index[kTime]], heading, pitch * deg,
           roll * deg, 0.0, 1, 1, 0u, field * 1e3, dip, heading, 0.0, 1);
  }
  return 0;
}
