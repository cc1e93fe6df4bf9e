// TEMPORARY diagnostics (not committed).
#include <algorithm>
#include <cstdio>
#include <fstream>
#include "test_bounce_support.h"
#include "q3light/radiosity_sampling.h"
TEST(Diag, Outliers) {
    q3test::LoadedMap m;
    std::vector<std::string> argv = {"q3light", "-light", "-fs_basepath", "/usr/share/games/openarena", "-fs_basegame", "baseoa", "/work/main/build-bounce/bench-bounce/work/oacmpdm5/maps/oacmpdm5.map"};
    std::vector<char*> ptrs; for (auto& a : argv) ptrs.push_back(a.data());
    m.options = *q3l::parseLightOptions(int(ptrs.size()), ptrs.data());
    m.bsp = std::make_unique<bsp::Bsp>(bsp::readBsp(m.options.bspPath));
    std::vector<bsp::Entity> le; for (auto& e : bsp::readMap(m.options.mapPath).entities) le.push_back(e.entity);
    auto srf = bsp::readSrfIfPresent(std::filesystem::path(m.options.bspPath).replace_extension(".srf").string());
    m.fs = std::make_unique<bsp::FileSystem>(bsp::FileSystemOptions{m.options.basePaths, m.options.baseGame, m.options.game});
    m.shaders = std::make_unique<bsp::ShaderLibrary>(bsp::ShaderLibrary::loadAll(*m.fs));
    m.scene = std::make_unique<q3l::Scene>(q3l::buildScene(*m.bsp, *m.shaders, *m.fs, srf, std::move(le), m.options));
    m.tracer = std::make_unique<q3l::RayTracer>(*m.scene);
    m.lights = q3l::createLights(*m.scene, m.options);
    std::vector<q3l::LightmapRequest> req;
    for (size_t i = 0; i < m.bsp->surfaces.size(); ++i) if (m.scene->materials[i].mode == q3l::LightingMode::Lightmap) req.push_back({int(i), m.scene->materials[i].sampleSize, m.scene->materials[i].lightmapAxis});
    m.layout = q3l::allocateLightmaps(*m.bsp, req, m.options.lightmapSize);
    m.lightDirect();
    std::vector<float> refs[2];
    size_t nflat = 0; for (size_t g = 0; g < m.layout.grids.size(); ++g) for (size_t k = 0; k < m.direct.grids[g].size(); ++k) nflat += m.layout.grids[g].mapped[k] ? 3 : 0;
    for (int k = 0; k < 2; ++k) { refs[k].resize(nflat); std::ifstream in("/work/main/build-bounce/bench-bounce/oacmpdm5-reference-b2-r512-s" + std::to_string(k) + ".f32", std::ios::binary); in.read((char*)refs[k].data(), nflat * 4); ASSERT_TRUE(bool(in)); }
    q3l::BounceSettings s; s.maxBounces = 2; s.raysPerPatch = 64; s.patchSize = 32;
    q3l::LuxelLight light = m.direct; q3l::BounceStats st;
    auto sol = q3l::solveBounce(*m.scene, *m.tracer, m.layout, light, s, st);
    struct G { size_t g; double se, refInd, runInd; int n; };
    std::vector<G> gs; size_t f = 0; double total = 0;
    for (size_t g = 0; g < m.layout.grids.size(); ++g) { G e{g, 0, 0, 0, 0}; for (size_t k = 0; k < m.direct.grids[g].size(); ++k) { if (!m.layout.grids[g].mapped[k]) continue; double ref = 0.5 * (refs[0][f] + refs[1][f]); double d = light.grids[g][k].x - ref; e.se += d * d; e.refInd += ref - m.direct.grids[g][k].x; e.runInd += light.grids[g][k].x - m.direct.grids[g][k].x; ++e.n; f += 3; } total += e.se; gs.push_back(e); }
    std::sort(gs.begin(), gs.end(), [](auto& a, auto& b) { return a.se > b.se; });
    std::printf("total SE %.1f over %zu luxels\n", total, nflat / 3);
    for (int k = 0; k < 12; ++k) { auto& e = gs[k]; auto& G = m.layout.grids[e.g]; int np = 0, nc = 0; double area = 0;
        for (size_t p = 0; p < sol.patches().size(); ++p) if (sol.patches()[p].grid == int(e.g)) { ++np; area += sol.patches()[p].area; }
        std::printf("grid %zu surf %d type %d %s %dx%d ss %.1f: SE %.1f (%.1f%%) luxels %d patches %d area %.1f ref ind %.2f run ind %.2f\n", e.g, G.surface, m.bsp->surfaces[G.surface].surfaceType, m.scene->materials[G.surface].shaderName.c_str(), G.width, G.height, G.sampleSize, e.se, 100 * e.se / total, e.n, np, area, e.refInd / e.n, e.runInd / e.n); (void)nc; }
    {
        const int surf = 534; auto& sf = m.bsp->surfaces[surf]; int g = sol.patches().gridOfSurface(surf); auto& G = m.layout.grids[g];
        std::printf("surf %d verts %d idx %d planeNormal %.3f %.3f %.3f\n", surf, sf.numVerts, sf.numIndexes, G.planeNormal.x, G.planeNormal.y, G.planeNormal.z);
        for (int k = 0; k < sf.numVerts; ++k) { auto& v = m.bsp->drawVerts[sf.firstVert + k]; std::printf("   v %.2f %.2f %.2f n %.2f %.2f %.2f\n", v.xyz[0], v.xyz[1], v.xyz[2], v.normal[0], v.normal[1], v.normal[2]); }
        for (size_t p = 0; p < sol.patches().size(); ++p) { auto& P = sol.patches()[p]; if (P.grid != g) continue;
            std::printf("  patch %zu area %.1f receives %d near %d buried %d indirect %.2f E %.2f centre %.1f %.1f %.1f\n", p, P.area, P.receives, P.nearSolid, P.partlyBuried, sol.indirect()[p].x, sol.patches().meanOverPatch(p, m.direct.grids[g]).x, P.centre.x, P.centre.y, P.centre.z);
            q3l::sampling::RayStream st(p);
            for (uint32_t k = 0; k < 6; ++k) { auto smp = sol.patches().samplePoint(p, st.position(k)); auto o = sol.patches().rayOrigin(p, smp); auto d = q3l::sampling::cosineDirection(smp.normal, st.direction(k)); auto h = m.tracer->intersect(o, d, 4e5f); int t = sol.patches().locate(o, d, h);
                std::printf("     ray o %.1f %.1f %.1f d %.2f %.2f %.2f t %.1f surf %d -> patch %d radiosity %.2f\n", o.x, o.y, o.z, d.x, d.y, d.z, h.t, h.surface, t, t >= 0 ? sol.radiosity()[t].x : -1.0f); }
        }
        std::printf("  luxel direct row: "); for (int i = 0; i < G.width; ++i) std::printf("%.0f ", m.direct.grids[g][G.index(i, G.height / 2)].x); std::printf("\n");
    }
    {
        const int surf = 534; int g = sol.patches().gridOfSurface(surf); auto& G = m.layout.grids[g];
        size_t f = 0; for (int gg = 0; gg < g; ++gg) for (size_t k = 0; k < m.direct.grids[gg].size(); ++k) f += m.layout.grids[gg].mapped[k] ? 3 : 0;
        q3l::PatchSet fine(*m.scene, m.layout, q3l::PatchOptions{1.0f});
        auto& area = fine.luxelArea(g);
        for (int j = 0; j < G.height; ++j) { for (int i = 0; i < G.width; ++i) { size_t k = G.index(i, j); if (!G.mapped[k]) { std::printf("    .     "); continue; } double ref = 0.5 * (refs[0][f] + refs[1][f]); std::printf("%5.1f/%3.0f ", ref - m.direct.grids[g][k].x, area[k]); f += 3; } std::printf("\n"); }
    }
    {
        const int surf = 534; int g = sol.patches().gridOfSurface(surf); auto& G = m.layout.grids[g];
        q3l::PatchSet fine(*m.scene, m.layout, q3l::PatchOptions{1.0f});
        int target = fine.blocks(g).patchOfBlock[fine.blocks(g).index(fine.blocks(g).blockOfX(1), fine.blocks(g).blockOfY(4))];
        auto& T = fine[size_t(target)];
        std::printf("target %d area %.1f centre %.2f %.2f %.2f luxels %d-%d x %d-%d blocks %u\n", target, T.area, T.centre.x, T.centre.y, T.centre.z, T.luxelX0, T.luxelX1, T.luxelY0, T.luxelY1, T.blockCount);
        std::vector<std::pair<double, size_t>> contrib;
        for (size_t j = 0; j < fine.size(); ++j) {
            if (glm::length(fine[j].centre - T.centre) > 300.0f) continue;
            auto row = q3l::estimateFormFactors(fine, *m.tracer, j, 256, 3);
            double f = 0; for (auto [k, v] : row) if (k == target) f = v;
            if (f == 0) continue;
            double e = fine.meanOverPatch(j, m.direct.grids[fine[j].grid]).x;
            contrib.push_back({fine[j].area * f * e * 0.55 / T.area, j});
        }
        std::sort(contrib.rbegin(), contrib.rend());
        for (int k = 0; k < 8 && k < int(contrib.size()); ++k) { auto& P = fine[contrib[k].second]; std::printf("  from %zu surf %d (%s) area %.1f centre %.1f %.1f %.1f n %.2f %.2f %.2f: %.2f near %d\n", contrib[k].second, P.surface, m.scene->materials[P.surface].shaderName.c_str(), P.area, P.centre.x, P.centre.y, P.centre.z, P.normal.x, P.normal.y, P.normal.z, contrib[k].first, P.nearSolid); }
        (void)G;
    }
}
