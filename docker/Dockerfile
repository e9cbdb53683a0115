# coaxsim container image: build with the Rust toolchain, run from a slim image holding only the
# binary and the default parameters, as an unprivileged user. Build from the repository root:
#   docker build -f docker/Dockerfile -t coaxsim .
FROM rust:1-slim-bookworm AS build
WORKDIR /src
# The dependencies in a layer of their own, built from the manifest and lock file with stub
# targets, so that a change to the source rebuilds only coaxsim itself.
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches \
    && echo 'fn main() {}' > src/main.rs \
    && touch src/lib.rs \
    && echo 'fn main() {}' > benches/step.rs \
    && echo 'fn main() {}' > benches/replay.rs \
    && echo 'fn main() {}' > benches/fleet.rs \
    && cargo build --release --locked --bin coaxsim \
    && rm -rf src benches
COPY assets assets
COPY params params
COPY benches benches
# The bench embeds the shipped Fig 4.1 scenario.
COPY scripts/scenarios scripts/scenarios
# The build script records the commit for `coaxsim --version` ("unknown" here: no .git).
COPY build.rs build.rs
COPY src src
# Newer than the stubs' build, so cargo rebuilds the crate from the real source.
RUN touch src/main.rs src/lib.rs \
    && cargo build --release --locked --bin coaxsim

FROM debian:bookworm-slim
RUN useradd --create-home --uid 1000 --user-group coaxsim \
    && mkdir -p /work \
    && chown coaxsim:coaxsim /work
COPY --from=build /src/target/release/coaxsim /usr/local/bin/coaxsim
COPY params /opt/coaxsim/params
USER coaxsim
WORKDIR /work
# 5760/tcp: MAVLink TCP server; 14550/udp: MAVLink UDP (use --endpoint udpin:0.0.0.0:14550 to
# receive on it); 9002/udp: ArduPilot SITL physics (--sitl ardupilot); 6760/tcp: the true-state
# MAVLink link in SITL mode.
EXPOSE 5760/tcp 14550/udp 9002/udp 6760/tcp
ENTRYPOINT ["coaxsim"]
CMD ["run"]
