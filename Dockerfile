# ART-IQN Flight Lab. Build stage: the README's set-up and test command (portable, no
# -march=native), so an image only exists when the suite passed. Runtime stage: the artiqn binary,
# the dashboard, the migrations and the shipped models; the database lives on the /data volume.
#   docker build -t artiqn .
#   docker run -p 8080:8080 -p 8081:8081 -e ARTIQN_TOKEN=change-me -v artiqn-data:/data artiqn
FROM debian:12 AS build
WORKDIR /src
COPY . .
ENV ARTIQN_NATIVE=OFF
RUN ./scripts/test

FROM debian:12-slim AS runtime
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libcpp-httplib0.11 libsqlite3-0 libgomp1 libusb-1.0-0 ca-certificates \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/artiqn /usr/local/bin/artiqn
COPY --from=build /src/web /opt/artiqn/web
COPY --from=build /src/migrations /opt/artiqn/migrations
COPY --from=build /src/models /opt/artiqn/models
VOLUME /data
EXPOSE 8080 8081
# The token comes from the environment (ARTIQN_TOKEN): serving beyond loopback refuses to start
# without one.
ENTRYPOINT ["artiqn", "serve", "--host", "0.0.0.0", "--data", "/data", "--web", "/opt/artiqn/web", \
            "--migrations", "/opt/artiqn/migrations", "--models", "/opt/artiqn/models"]
