# ART-IQN Flight Lab. Build stage: the README's set-up and build (portable, no -march=native),
# the artiqn binary alone: CI runs the whole suite just before it builds the image, and running
# it again in here would double CI's time. Runtime stage: the binary, what the dashboard loads,
# the migrations and the shipped models, run by a user who is not root; the database lives on
# the /data volume.
#   scripts/image   (podman on this kind of machine: builds, runs and smoke-tests the image)
#   docker build -t artiqn .
#   docker run -p 8080:8080 -p 8081:8081 -e ARTIQN_TOKEN=change-me -v artiqn-data:/data artiqn
FROM debian:12 AS build
WORKDIR /src
# Set-up first, from the files it reads, so a change to the sources reuses its layer.
COPY scripts/setup scripts/setup
COPY web/package.json web/package-lock.json web/
# npm fetches over TLS: where the network in between re-signs it, the CA bundle of the host that
# builds comes in as the build secret host_ca, for this step only (never in a layer).
RUN --mount=type=secret,id=host_ca \
    if [ -s /run/secrets/host_ca ]; then export NODE_EXTRA_CA_CERTS=/run/secrets/host_ca; fi \
 && ARTIQN_SETUP_WEB=production ./scripts/setup
COPY . .
# No .git in the context (.dockerignore): scripts/image passes the revision for the model files.
ARG ARTIQN_GIT_REV=unknown
RUN ARTIQN_NATIVE=OFF ARTIQN_TARGET=artiqn ./scripts/build
# Exactly what the runtime stage takes, in one tree: the server only ever reads models/NAME.model
# (no subfolders), and serves only index.html, css/, js/ and uPlot of web/.
RUN app=/stage/opt/artiqn \
 && mkdir -p /stage/usr/local/bin "$app/web/node_modules" "$app/models" \
 && cp build/artiqn /stage/usr/local/bin/ \
 && cp -r web/index.html web/css web/js "$app/web/" \
 && cp -r web/node_modules/uplot "$app/web/node_modules/" \
 && cp -r migrations "$app/" \
 && cp models/*.model "$app/models/"

FROM debian:12-slim AS runtime
# The shared libraries `ldd build/artiqn` names, and nothing to compile with.
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libcpp-httplib0.11 libsqlite3-0 libgomp1 libusb-1.0-0 \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin \
 && useradd --system --user-group --home-dir /data --shell /usr/sbin/nologin artiqn \
 && mkdir /data && chown artiqn:artiqn /data
COPY --from=build /stage/ /
USER artiqn
# A new named volume takes /data's owner from the image, so the user above can write to it.
VOLUME /data
EXPOSE 8080 8081
# The token comes from the environment (ARTIQN_TOKEN): serving beyond loopback refuses to start
# without one. Arguments after the image name are added (e.g. --port 9000 --ws-port 9001).
ENTRYPOINT ["artiqn", "serve", "--host", "0.0.0.0", "--data", "/data", "--web", "/opt/artiqn/web", \
            "--migrations", "/opt/artiqn/migrations", "--models", "/opt/artiqn/models"]
