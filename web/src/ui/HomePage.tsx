import { Link } from 'react-router-dom';
import { DemoOffer } from './DemoPage';
import { SessionList } from './SessionList';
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
      <h2>Your sessions</h2>
      <SessionList limit={5} />
      <p>
        <Link to="/sessions">All sessions, or a new one</Link>
      </p>
    </section>
  );
}
