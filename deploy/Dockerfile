# guidanced in a container: build stage with the Debian 12 toolchain, slim runtime stage, non-root.
#   docker build -f deploy/Dockerfile -t walkguide .
#   docker run --rm -p 8080:8080 -e WALKGUIDE_TOKEN=change-me walkguide
# Inside the container guidanced binds 0.0.0.0 (to be reachable through the port mapping), so a
# token is required: give WALKGUIDE_TOKEN or mount a token file and pass --token-file.
FROM debian:12 AS build
RUN apt-get update && apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build ca-certificates \
      libeigen3-dev libopencv-dev libbullet-dev libboost-dev nlohmann-json3-dev \
      nodejs npm \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DWALKGUIDE_TESTS=OFF \
    && cmake --build /build --target guidanced -j2 \
    && if [ -f web/package.json ]; then cd web && npm ci --no-audit --no-fund && npm run build; fi

FROM debian:12-slim AS runtime
RUN apt-get update && apt-get install -y --no-install-recommends \
      libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
      libbullet3.24 \
    && rm -rf /var/lib/apt/lists/* \
    && groupadd --system walkguide && useradd --system --gid walkguide --no-create-home --shell /usr/sbin/nologin walkguide
COPY --from=build /build/server/guidanced /usr/local/bin/guidanced
COPY --from=build /src/sim/robots /usr/share/walkguide/robots
COPY --from=build /src/sim/scenarios /usr/share/walkguide/scenarios
COPY --from=build /src/web/dist /usr/share/walkguide/web
COPY deploy/guidanced.example.json /etc/walkguide/guidanced.json
ENV WALKGUIDE_DATA_DIR=/usr/share/walkguide
USER walkguide:walkguide
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s CMD ["/bin/sh", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /api/v1/health HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q '\"ok\"' <&3"]
ENTRYPOINT ["/usr/local/bin/guidanced"]
CMD ["--config", "/etc/walkguide/guidanced.json", "--bind", "0.0.0.0"]
