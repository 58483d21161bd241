import { DemoOffer } from './DemoPage';
import { PRODUCT_NAME } from './product';
import { ServerStatusLine } from './ServerStatusLine';

export function HomePage() {
  return (
    <section className="home">
      <h1 className="home__title">{PRODUCT_NAME}</h1>
      <p className="home__lede">
        Motion capture for people who cannot pay for one: five accelerometers on an actor's limbs,
        recorded through any sound card, turned into animation.
      </p>
      <ServerStatusLine />
      <DemoOffer />
    </section>
  );
}
