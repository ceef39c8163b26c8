/* Embree 3 on radcache's kernel-benchmark rays: the same triangles and rays
 * (`radcache bench --dump-rays DIR`), traced one ray at a time with
 * rtcIntersect1 / rtcOccluded1 on one thread. A measuring tool only; radcache
 * never links Embree. Build and run: benches/embree/run.sh. */
#include <embree3/rtcore.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static float *read_floats(const char *dir, const char *name, size_t *count) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "%s: cannot open\n", path); exit(1); }
    fseek(f, 0, SEEK_END);
    long bytes = ftell(f);
    fseek(f, 0, SEEK_SET);
    float *data = malloc(bytes);
    if (!data || fread(data, 1, bytes, f) != (size_t)bytes) { fprintf(stderr, "%s: short read\n", path); exit(1); }
    fclose(f);
    *count = bytes / sizeof(float);
    return data;
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void set_ray(struct RTCRay *r, const float *f) {
    r->org_x = f[0]; r->org_y = f[1]; r->org_z = f[2]; r->tnear = 0.0f;
    r->dir_x = f[3]; r->dir_y = f[4]; r->dir_z = f[5]; r->time = 0.0f;
    r->tfar = f[6]; r->mask = 0xffffffff; r->id = 0; r->flags = 0;
}

/* Rays per second over repeated passes lasting at least 0.3 s (as radcache's bench). */
static double trace(RTCScene scene, const float *rays, size_t n, int shadow, size_t *hits) {
    struct RTCIntersectContext ctx;
    double t0 = now();
    size_t traced = 0;
    *hits = 0;
    while (traced == 0 || now() - t0 < 0.3) {
        for (size_t i = 0; i < n; i++) {
            if (shadow) {
                struct RTCRay r;
                set_ray(&r, rays + 7 * i);
                rtcInitIntersectContext(&ctx);
                rtcOccluded1(scene, &ctx, &r);
                *hits += r.tfar < 0.0f;
            } else {
                struct RTCRayHit rh;
                set_ray(&rh.ray, rays + 7 * i);
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                rtcInitIntersectContext(&ctx);
                rtcIntersect1(scene, &ctx, &rh);
                *hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
            }
        }
        traced += n;
    }
    return traced / (now() - t0);
}

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: %s DIR  (from radcache bench --dump-rays DIR)\n", argv[0]); return 2; }
    size_t nt, nc, ns;
    float *tris = read_floats(argv[1], "triangles.f32", &nt);
    float *closest = read_floats(argv[1], "closest.f32", &nc);
    float *shadow = read_floats(argv[1], "shadow.f32", &ns);
    nt /= 9; nc /= 7; ns /= 7;
    RTCDevice device = rtcNewDevice("threads=1");
    RTCScene scene = rtcNewScene(device);
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *v = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * nt);
    unsigned *ix = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt);
    memcpy(v, tris, 9 * nt * sizeof(float));
    for (unsigned i = 0; i < 3 * nt; i++) ix[i] = i;
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    double b0 = now();
    rtcCommitScene(scene);
    double build = now() - b0;
    size_t hc, hs;
    double rc = trace(scene, closest, nc, 0, &hc);
    double rs = trace(scene, shadow, ns, 1, &hs);
    printf("{\"triangles\": %zu, \"build_s\": %.4f, \"closest_rays\": %zu, \"closest_rays_per_second_per_core\": %.0f, "
           "\"shadow_rays\": %zu, \"shadow_rays_per_second_per_core\": %.0f, \"embree\": \"%d.%d.%d\"}\n",
           nt, build, nc, rc, ns, rs, RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH);
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
    return 0;
}
