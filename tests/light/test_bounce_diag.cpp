// TEMPORARY diagnostics (not committed).
#include <algorithm>
#include <cstdio>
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
    q3l::BounceSettings s; s.maxBounces = 2; s.raysPerPatch = 64; s.patchSize = 16;
    q3l::LuxelLight light = m.direct; q3l::BounceStats st;
    auto sol = q3l::solveBounce(*m.scene, *m.tracer, m.layout, light, s, st);
    std::vector<size_t> order(sol.patches().size()); for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return sol.indirect()[a].x > sol.indirect()[b].x; });
    double tot = 0; for (auto& p : sol.patches().patches()) tot += p.area;
    { auto& P = sol.patches()[175490]; auto& g = m.layout.grids[P.grid]; auto& sf = m.bsp->surfaces[P.surface];
      std::printf("source 175490: surf %d type %d %s normal %.3f %.3f %.3f grid n %.3f %.3f %.3f axis %d pieces %u centre %.2f %.2f %.2f near %d\n", P.surface, sf.surfaceType, m.scene->materials[P.surface].shaderName.c_str(), P.normal.x, P.normal.y, P.normal.z, g.planeNormal.x, g.planeNormal.y, g.planeNormal.z, g.projectionAxis, P.pieceCount, P.centre.x, P.centre.y, P.centre.z, P.nearSolid);
      for (int k = 0; k < sf.numVerts; ++k) { auto& v = m.bsp->drawVerts[sf.firstVert + k]; std::printf("   v %.3f %.3f %.3f n %.3f %.3f %.3f\n", v.xyz[0], v.xyz[1], v.xyz[2], v.normal[0], v.normal[1], v.normal[2]); }
      q3l::sampling::RayStream st(175490);
      for (uint32_t k = 0; k < 4; ++k) { auto smp = sol.patches().samplePoint(175490, st.position(k)); auto o = sol.patches().rayOrigin(175490, smp); auto d = q3l::sampling::cosineDirection(smp.normal, st.direction(k)); auto h = m.tracer->intersect(o, d, 4e5f);
        std::printf("   sample %.3f %.3f %.3f n %.3f %.3f %.3f origin %.3f %.3f %.3f dir %.3f %.3f %.3f hit t %.4f surf %d\n", smp.position.x, smp.position.y, smp.position.z, smp.normal.x, smp.normal.y, smp.normal.z, o.x, o.y, o.z, d.x, d.y, d.z, h.t, h.surface); }
    }
    {
        const int T = int(order[2]);
        auto& PT = sol.patches()[size_t(T)];
        double tot = 0; for (auto& p : sol.patches().patches()) tot += p.area;
        for (size_t j = 0; j < sol.patches().size(); ++j) {
            auto& P = sol.patches()[j];
            if (glm::length(P.centre - PT.centre) > 40.0f) continue;
            auto row = q3l::estimateFormFactors(sol.patches(), *m.tracer, j, 4096, 1);
            double f = 0; for (auto [k, v] : row) if (k == T) f = v;
            auto& g = m.layout.grids[P.grid];
            std::printf("near %zu surf %d area %.3f E %.1f F->T %.4f  A F / A_T %.4f grid %dx%d ss %.1f\n", j, P.surface, P.area, m.direct.grids[P.grid][g.index(P.luxelX0, P.luxelY0)].x, f, P.area * f / PT.area, g.width, g.height, g.sampleSize);
        }
    }
    for (int T : {int(order[2]), int(order[0])}) {
        auto& P = sol.patches()[size_t(T)];
        glm::vec3 lo(1e9f), hi(-1e9f); for (auto& pc : sol.patches().pieces(size_t(T))) for (auto v : {pc.a, pc.b, pc.c}) { lo = glm::min(lo, v); hi = glm::max(hi, v); }
        std::printf("target %d pieces bbox %.1f %.1f %.1f - %.1f %.1f %.1f area %.2f\n", T, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z, P.area);
        int shown = 0;
        for (size_t j = 0; j < sol.patches().size() && shown < 12; j += 7) {
            q3l::sampling::RayStream st(j);
            for (uint32_t k = 0; k < 64; ++k) {
                auto smp = sol.patches().samplePoint(j, st.position(k));
                auto o = sol.patches().rayOrigin(j, smp);
                auto d = q3l::sampling::cosineDirection(smp.normal, st.direction(k));
                auto h = m.tracer->intersect(o, d, 4e5f);
                if (sol.patches().locate(o, d, h) == T) { auto q = o + d * h.t; if (shown++ < 12) std::printf("  from %zu: hit surf %d at %.2f %.2f %.2f n %.2f %.2f %.2f\n", j, h.surface, q.x, q.y, q.z, h.normal.x, h.normal.y, h.normal.z); }
            }
        }
    }
    for (int k = 0; k < 15; ++k) { auto& p = sol.patches()[order[k]]; auto& g = m.layout.grids[p.grid];
        std::printf("patch %zu indirect %.1f area %.3f (avg %.1f) surf %d type %d shader %s grid %dx%d axis %d n %.2f %.2f %.2f block %d,%d receives %d buried %d near %d E %.1f\n", order[k], sol.indirect()[order[k]].x, p.area, tot / order.size(), p.surface, m.bsp->surfaces[p.surface].surfaceType, m.scene->materials[p.surface].shaderName.c_str(), g.width, g.height, g.projectionAxis, g.planeNormal.x, g.planeNormal.y, g.planeNormal.z, p.blockX, p.blockY, p.receives, p.partlyBuried, p.nearSolid, m.direct.grids[p.grid][g.index(p.luxelX0, p.luxelY0)].x); }
}
