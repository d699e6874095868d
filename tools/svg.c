#include "svg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

int svg_plot(const char *file, const char *title, const svg_layer_t *layers, size_t n_layers)
{
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t l = 0; l < n_layers; l++) {
        for (size_t i = 0; i < layers[l].n; i++) {
            const double x = layers[l].xy[i * layers[l].stride];
            const double y = layers[l].xy[i * layers[l].stride + 1];
            if (!isfinite(x) || !isfinite(y)) continue;
            x0 = fmin(x0, x);
            x1 = fmax(x1, x);
            y0 = fmin(y0, y);
            y1 = fmax(y1, y);
        }
    }
    if (!(x1 >= x0)) {
        x0 = y0 = -1;
        x1 = y1 = 1;
    }
    const double pad = 0.05 * fmax(x1 - x0, y1 - y0) + 1.0;
    x0 -= pad;
    x1 += pad;
    y0 -= pad;
    y1 += pad;
    const double W = 900.0;
    const double sc = W / fmax(x1 - x0, y1 - y0);
    const double w = (x1 - x0) * sc;
    const double h = (y1 - y0) * sc;
    FILE *fp = fopen(file, "w");
    if (fp == NULL) {
        fprintf(stderr, "lslam: cannot write %s: %s\n", file, strerror(errno));
        return -1;
    }
    const double top = 40.0;
    const double legend = 22.0 * (double)n_layers + 10.0;
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\" font-size=\"14\">\n", w + 20, h + top + legend + 20);
    fprintf(fp, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    fprintf(fp, "<text x=\"10\" y=\"24\" font-size=\"16\">%s</text>\n", title);
    /* 10 m grid */
    const double step = (x1 - x0) > 400 ? 50.0 : 10.0;
    fprintf(fp, "<g stroke=\"#eee\" stroke-width=\"1\">\n");
    for (double gx = ceil(x0 / step) * step; gx <= x1; gx += step) {
        const double px = 10 + (gx - x0) * sc;
        fprintf(fp, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", px, top, px, top + h);
    }
    for (double gy = ceil(y0 / step) * step; gy <= y1; gy += step) {
        const double py = top + (y1 - gy) * sc;
        fprintf(fp, "<line x1=\"10\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", py, 10 + w, py);
    }
    fprintf(fp, "</g>\n");
    for (size_t l = 0; l < n_layers; l++) {
        const svg_layer_t *L = &layers[l];
        if (L->style == SVG_LINE || L->style == SVG_DASH) {
            fprintf(fp, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\"%s points=\"", L->color,
                    L->style == SVG_DASH ? " stroke-dasharray=\"5,4\"" : "");
            for (size_t i = 0; i < L->n; i++) {
                const double x = L->xy[i * L->stride];
                const double y = L->xy[i * L->stride + 1];
                if (isfinite(x) && isfinite(y)) {
                    fprintf(fp, "%.1f,%.1f ", 10 + (x - x0) * sc, top + (y1 - y) * sc);
                }
            }
            fprintf(fp, "\"/>\n");
        } else {
            for (size_t i = 0; i < L->n; i++) {
                const double px = 10 + (L->xy[i * L->stride] - x0) * sc;
                const double py = top + (y1 - L->xy[i * L->stride + 1]) * sc;
                if (!isfinite(px) || !isfinite(py)) continue;
                if (L->style == SVG_DOTS) {
                    fprintf(fp, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"none\" stroke=\"%s\"/>\n", px, py,
                            L->color);
                } else {
                    fprintf(fp, "<path d=\"M%.1f %.1fl6 6m0 -6l-6 6\" stroke=\"%s\" stroke-width=\"1.5\"/>\n",
                            px - 3, py - 3, L->color);
                }
            }
        }
        const double ly = top + h + 22.0 * (double)(l + 1);
        fprintf(fp, "<rect x=\"14\" y=\"%.0f\" width=\"18\" height=\"4\" fill=\"%s\"/>"
                    "<text x=\"40\" y=\"%.0f\">%s</text>\n", ly - 6, L->color, ly, L->label);
    }
    fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" fill=\"#888\">grid %.0f m</text>\n", w - 80, top + h + 22, step);
    fprintf(fp, "</svg>\n");
    const int bad = ferror(fp);
    fclose(fp);
    return bad ? -1 : 0;
}

int svg_heatmap(const char *file, const char *title, const char *const *rows, size_t n_rows,
                const char *const *cols, size_t n_cols, const double *values, const char *note)
{
    FILE *fp = fopen(file, "w");
    if (fp == NULL) {
        fprintf(stderr, "lslam: cannot write %s: %s\n", file, strerror(errno));
        return -1;
    }
    const double cw = 130.0;
    const double ch = 44.0;
    const double lx = 150.0;
    const double ty = 70.0;
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\" font-size=\"14\">\n", lx + cw * (double)n_cols + 20,
            ty + ch * (double)n_rows + 60);
    fprintf(fp, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
    fprintf(fp, "<text x=\"10\" y=\"24\" font-size=\"16\">%s</text>\n", title);
    for (size_t c = 0; c < n_cols; c++) {
        fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">%s</text>\n", lx + cw * ((double)c + 0.5),
                ty - 10, cols[c]);
    }
    for (size_t r = 0; r < n_rows; r++) {
        fprintf(fp, "<text x=\"10\" y=\"%.0f\">%s</text>\n", ty + ch * ((double)r + 0.6), rows[r]);
        for (size_t c = 0; c < n_cols; c++) {
            const double v = values[r * n_cols + c];
            /* log scale: 0.5 -> green, 1 -> white, 2 -> red */
            double t = isfinite(v) && v > 0 ? log2(v) : 0.0;
            if (t > 1) t = 1;
            if (t < -1) t = -1;
            const int R = t > 0 ? 255 : (int)(255 * (1 + t));
            const int G = t < 0 ? 255 : (int)(255 * (1 - t));
            const int B = (int)(255 * (1 - fabs(t)));
            fprintf(fp, "<rect x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" fill=\"rgb(%d,%d,%d)\" "
                        "stroke=\"#999\"/>\n", lx + cw * (double)c, ty + ch * (double)r, cw, ch, R, G, B);
            fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">%.2f</text>\n",
                    lx + cw * ((double)c + 0.5), ty + ch * ((double)r + 0.62), v);
        }
    }
    if (note != NULL) {
        fprintf(fp, "<text x=\"10\" y=\"%.0f\" fill=\"#555\">%s</text>\n", ty + ch * (double)n_rows + 30, note);
    }
    fprintf(fp, "</svg>\n");
    const int bad = ferror(fp);
    fclose(fp);
    return bad ? -1 : 0;
}
